# The domain-agnostic engine: a shared library whose public headers (include/iif) are the SDK
# that built-in nodes and third-party plugins compile against.
file(GLOB IIF_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(iif_engine SHARED ${IIF_ENGINE_SOURCES})
add_library(iif::engine ALIAS iif_engine)
# iif/version.h is generated from the project version: plugins record it (iif/build_info.h).
configure_file(include/iif/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/iif/version.h @ONLY)
target_include_directories(iif_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(iif_engine
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb Threads::Threads ${CMAKE_DL_LIBS} iif_warnings)
set_target_properties(iif_engine PROPERTIES OUTPUT_NAME iif_engine VERSION ${PROJECT_VERSION} SOVERSION 0)

# The SDK install (component "sdk"): headers, the library, and a CMake package so that a plugin
# builds with find_package(iif) + target_link_libraries(... iif::engine). See docs/plugins.md.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(iif_engine PROPERTIES EXPORT_NAME engine)
install(TARGETS iif_engine EXPORT iifTargets COMPONENT sdk
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/iif DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT sdk FILES_MATCHING PATTERN "*.h")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/iif/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/iif COMPONENT sdk)
install(EXPORT iifTargets NAMESPACE iif:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/iif COMPONENT sdk)
# The package reports the ABI version the headers define (one source of truth: iif/build_info.h).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/iif/build_info.h IIF_ABI_LINE REGEX "^#define IIF_ABI_VERSION ")
string(REGEX REPLACE "^#define IIF_ABI_VERSION ([0-9]+)u.*" "\\1" IIF_ABI_VERSION "${IIF_ABI_LINE}")
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/iifConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/iifConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/iif)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/iifConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/iifConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/iifConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/iif COMPONENT sdk)

# oneTBB 2021's flow graph downcasts task memory before the task object is constructed
# (detail/_flow_graph_impl.h, allocate_task), which UBSan's vptr check reports although the
# code never reads the vptr. Only the file that instantiates the flow graph opts out of that one
# check; every other sanitizer check stays on for it, and vptr stays on everywhere else.
if(IIF_SANITIZE)
  set_source_files_properties(src/executor.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=vptr")
endif()
