file(GLOB IIF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(iif ${IIF_CLI_SOURCES})
target_link_libraries(iif PRIVATE iif::nodes_whole TBB::tbb iif_warnings)
