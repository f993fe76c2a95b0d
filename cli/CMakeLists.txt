include(GNUInstallDirs)
file(GLOB IIF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(iif ${IIF_CLI_SOURCES})
target_link_libraries(iif PRIVATE iif::nodes_whole TBB::tbb iif_warnings)
# Plugins built with the SDK's domain component resolve Scene / MaterialField code against iif
# itself: of the domain code it exports those symbols, and only those (nodes/domain_sdk.json).
target_link_libraries(iif PRIVATE iif_domain_exports)
set_target_properties(iif PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS iif RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)

if(IIF_BUILD_TESTS)
  add_test(NAME cli.scene_priors_under_train
    COMMAND ${CMAKE_COMMAND} -DIIF=$<TARGET_FILE:iif> -DWORK=${CMAKE_BINARY_DIR}/scene_priors_under_test
            -P ${CMAKE_CURRENT_SOURCE_DIR}/scene_priors_under_test.cmake)
  set_tests_properties(cli.scene_priors_under_train PROPERTIES LABELS cli TIMEOUT 120)
  add_test(NAME cli.keep_going
    COMMAND ${CMAKE_COMMAND} -DIIF=$<TARGET_FILE:iif> -DWORK=${CMAKE_BINARY_DIR}/keep_going_test
            -P ${CMAKE_CURRENT_SOURCE_DIR}/keep_going_test.cmake)
  set_tests_properties(cli.keep_going PROPERTIES LABELS cli TIMEOUT 300)
  add_test(NAME cli.verify_ignores_timings
    COMMAND ${CMAKE_COMMAND} -DIIF=$<TARGET_FILE:iif> -DWORK=${CMAKE_BINARY_DIR}/verify_timings_test
            -P ${CMAKE_CURRENT_SOURCE_DIR}/verify_timings_test.cmake)
  set_tests_properties(cli.verify_ignores_timings PROPERTIES LABELS cli TIMEOUT 120)
endif()
