# The domain-agnostic engine: a shared library whose public headers (include/iif) are the SDK
# that built-in nodes and third-party plugins compile against.
file(GLOB IIF_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(iif_engine SHARED ${IIF_ENGINE_SOURCES})
add_library(iif::engine ALIAS iif_engine)
target_include_directories(iif_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(iif_engine
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb Threads::Threads ${CMAKE_DL_LIBS} iif_warnings)
set_target_properties(iif_engine PROPERTIES OUTPUT_NAME iif_engine VERSION ${PROJECT_VERSION} SOVERSION 0)
