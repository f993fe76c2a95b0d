// What a plugin was compiled with, recorded where the host can read it before calling any of
// the plugin's C++ code: the iif ABI and SDK versions, the nlohmann-json version and ABI flags
// (json objects cross the boundary as parameters and values, and their layout depends on
// both), and the C++ standard library and its std::string ABI (std::string, shared_ptr and
// exceptions cross it too). IIF_PLUGIN exports the plugin's copy as iif_plugin_build_info();
// the engine compiles the host's copy from the same header, so both sides fill it the same way.
//
// The struct is plain C and only grows at its end: `size` says how much of it a plugin filled,
// so a newer host can still read an older plugin's fields and refuse it by name.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <nlohmann/json.hpp>

#include "iif/version.h"

// Bumped whenever the binary interface between host and plugin changes: the registry, the node
// contract, value classes, or the loading protocol (2: plugins export iif_plugin_build_info).
#define IIF_ABI_VERSION 2u

extern "C" {
enum iif_cxx_stdlib : uint32_t { IIF_STDLIB_OTHER = 0, IIF_STDLIB_LIBSTDCXX = 1, IIF_STDLIB_LIBCXX = 2 };

struct iif_build_info {
  uint32_t size;  // sizeof(iif_build_info) of the SDK that filled it
  uint32_t abi;   // IIF_ABI_VERSION
  uint32_t sdk_major, sdk_minor, sdk_patch;
  uint32_t json_major, json_minor, json_patch;
  uint32_t json_diagnostics;  // JSON_DIAGNOSTICS: 1 adds a parent pointer to every json value
  char json_namespace[64];    // nlohmann-json >= 3.11: its ABI namespace (version and ABI tags)
  uint32_t cxx_stdlib;        // iif_cxx_stdlib
  uint32_t cxx11_string_abi;  // libstdc++'s _GLIBCXX_USE_CXX11_ABI (std::string layout)
  uint32_t gxx_abi_version;   // __GXX_ABI_VERSION: mangling details, reported, not compared
  char compiler[64];          // __VERSION__, truncated: reported, not compared
};

using iif_plugin_build_info_fn = const iif_build_info* (*)();
}

#define IIF_BUILD_INFO_STR_INNER(x) #x
#define IIF_BUILD_INFO_STR(x) IIF_BUILD_INFO_STR_INNER(x)

namespace iif {

// The build information of the translation unit that includes this header.
inline iif_build_info this_build_info() {
  iif_build_info b{};
  b.size = sizeof(iif_build_info);
  b.abi = IIF_ABI_VERSION;
  b.sdk_major = IIF_SDK_VERSION_MAJOR;
  b.sdk_minor = IIF_SDK_VERSION_MINOR;
  b.sdk_patch = IIF_SDK_VERSION_PATCH;
  b.json_major = NLOHMANN_JSON_VERSION_MAJOR;
  b.json_minor = NLOHMANN_JSON_VERSION_MINOR;
  b.json_patch = NLOHMANN_JSON_VERSION_PATCH;
#if defined(JSON_DIAGNOSTICS)
  b.json_diagnostics = JSON_DIAGNOSTICS ? 1u : 0u;
#endif
#if defined(NLOHMANN_JSON_NAMESPACE)
  std::strncpy(b.json_namespace, IIF_BUILD_INFO_STR(NLOHMANN_JSON_NAMESPACE), sizeof(b.json_namespace) - 1);
#endif
#if defined(_LIBCPP_VERSION)
  b.cxx_stdlib = IIF_STDLIB_LIBCXX;
#elif defined(__GLIBCXX__)
  b.cxx_stdlib = IIF_STDLIB_LIBSTDCXX;
#else
  b.cxx_stdlib = IIF_STDLIB_OTHER;
#endif
#if defined(_GLIBCXX_USE_CXX11_ABI)
  b.cxx11_string_abi = _GLIBCXX_USE_CXX11_ABI ? 1u : 0u;
#else
  b.cxx11_string_abi = 0;
#endif
#if defined(__GXX_ABI_VERSION)
  b.gxx_abi_version = __GXX_ABI_VERSION;
#endif
#if defined(__VERSION__)
  std::strncpy(b.compiler, __VERSION__, sizeof(b.compiler) - 1);
#endif
  return b;
}

}  // namespace iif

namespace iif {

// Why a plugin built as `plugin` cannot be loaded into a host built as `host`, naming both
// sides ("built with nlohmann-json 3.10.5, this host with nlohmann-json 3.11.2; ..."), or ""
// when they are compatible. Compared: ABI version, SDK major.minor, nlohmann-json version and
// ABI flags, the C++ standard library and libstdc++'s std::string ABI. Not compared: the
// compiler and __GXX_ABI_VERSION (GCC and Clang plugins mix fine with libstdc++).
std::string build_mismatch(const iif_build_info& plugin, const iif_build_info& host);

}  // namespace iif
