# Domain code, one library per area (the areas are floors: nodes/floors.json, docs/architecture.md), plus
# one `iif_nodes` library holding every node recipe. Executables link iif_nodes whole-archive
# (iif::nodes_whole) so that the static node registrations are kept by the linker.
add_library(iif_nodes STATIC builtin.cpp)
target_include_directories(iif_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(iif_nodes PUBLIC iif_engine PRIVATE iif_warnings)

add_library(iif_nodes_whole INTERFACE)
target_link_libraries(iif_nodes_whole INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,iif_nodes>")
add_library(iif::nodes_whole ALIAS iif_nodes_whole)

# Lowest floor first, so that an area's `if(TARGET ...)` sees every area below it.
foreach(area core io scene render synth fusion learn ipt export eval relight)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# The domain component of the SDK (nodes/domain_sdk.json, docs/plugins.md): the listed headers,
# installed as include/iif/domain/<area>/<file> so that a plugin includes them exactly as the
# built-in nodes do ("scene/scene.h"), and the imported target iif::domain (that include folder
# + iif::engine). Their out-of-line code stays in the iif executable; iif_domain_exports (linked
# by cli/) exports the listed symbols from it, so that a dlopen'ed plugin resolves against them.
include(GNUInstallDirs)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/domain_sdk.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/domain_sdk.json IIF_DOMAIN_SDK)
string(JSON n_headers LENGTH "${IIF_DOMAIN_SDK}" headers)
math(EXPR last "${n_headers} - 1")
foreach(i RANGE ${last})
  string(JSON header GET "${IIF_DOMAIN_SDK}" headers ${i})
  get_filename_component(header_dir ${header} DIRECTORY)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/${header}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/iif/domain/${header_dir} COMPONENT domain)
endforeach()
add_library(iif_domain INTERFACE)
target_include_directories(iif_domain INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/iif/domain>)
target_link_libraries(iif_domain INTERFACE iif_engine)
set_target_properties(iif_domain PROPERTIES EXPORT_NAME domain)
install(TARGETS iif_domain EXPORT iifDomainTargets COMPONENT domain)
install(EXPORT iifDomainTargets NAMESPACE iif:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/iif COMPONENT domain)

# ld --dynamic-list: a pattern with '*' is a glob, anything else one exact demangled name.
set(dynamic_list "{\n  extern \"C++\" {\n")
string(JSON n_symbols LENGTH "${IIF_DOMAIN_SDK}" symbols)
math(EXPR last "${n_symbols} - 1")
foreach(i RANGE ${last})
  string(JSON symbol GET "${IIF_DOMAIN_SDK}" symbols ${i})
  if(symbol MATCHES "\\*")
    string(APPEND dynamic_list "    ${symbol};\n")
  else()
    string(APPEND dynamic_list "    \"${symbol}\";\n")
  endif()
endforeach()
string(APPEND dynamic_list "  };\n};\n")
set(IIF_DOMAIN_DYNAMIC_LIST ${CMAKE_CURRENT_BINARY_DIR}/domain_exports.list)
file(CONFIGURE OUTPUT ${IIF_DOMAIN_DYNAMIC_LIST} CONTENT "${dynamic_list}" @ONLY)  # rewritten only on change
add_library(iif_domain_exports INTERFACE)
target_link_options(iif_domain_exports INTERFACE "LINKER:--dynamic-list=${IIF_DOMAIN_DYNAMIC_LIST}")
set_property(TARGET iif_domain_exports PROPERTY INTERFACE_LINK_DEPENDS ${IIF_DOMAIN_DYNAMIC_LIST})
