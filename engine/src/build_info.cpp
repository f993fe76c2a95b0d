// build_mismatch (build_info.h): which part of a plugin's build makes it unsafe to load.
#include "iif/build_info.h"

#include <cstddef>

namespace iif {
namespace {

std::string version(uint32_t a, uint32_t b, uint32_t c) {
  return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
}

const char* stdlib_name(uint32_t s) {
  switch (s) {
    case IIF_STDLIB_LIBSTDCXX: return "libstdc++";
    case IIF_STDLIB_LIBCXX: return "libc++";
    default: return "an unknown C++ standard library";
  }
}

template <size_t N>
std::string text(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}

std::string compilers(const iif_build_info& plugin, const iif_build_info& host) {
  auto name = [](const iif_build_info& b) {
    std::string c = text(b.compiler);
    return c.empty() ? std::string("unknown") : c;
  };
  return " (plugin compiler " + name(plugin) + ", host compiler " + name(host) + ")";
}

}  // namespace

std::string build_mismatch(const iif_build_info& plugin, const iif_build_info& host) {
  if (plugin.abi != host.abi)
    return "built for iif ABI version " + std::to_string(plugin.abi) + ", this host has ABI version " +
           std::to_string(host.abi) + "; rebuild the plugin";
  // Same ABI, so the same struct: a shorter one is not something this SDK wrote.
  if (plugin.size < offsetof(iif_build_info, compiler))
    return "its build information is " + std::to_string(plugin.size) + " bytes, expected " +
           std::to_string(sizeof(iif_build_info)) + "; rebuild the plugin";
  if (plugin.sdk_major != host.sdk_major || plugin.sdk_minor != host.sdk_minor)
    return "built against iif SDK " + version(plugin.sdk_major, plugin.sdk_minor, plugin.sdk_patch) +
           ", this host is iif " + version(host.sdk_major, host.sdk_minor, host.sdk_patch) +
           " (major.minor must match); rebuild the plugin against this SDK";
  if (plugin.json_major != host.json_major || plugin.json_minor != host.json_minor || plugin.json_patch != host.json_patch)
    return "built with nlohmann-json " + version(plugin.json_major, plugin.json_minor, plugin.json_patch) +
           ", this host with nlohmann-json " + version(host.json_major, host.json_minor, host.json_patch) +
           " (json values cross the plugin boundary; the versions must match); rebuild the plugin against the host's";
  if (plugin.json_diagnostics != host.json_diagnostics)
    return "built with nlohmann-json JSON_DIAGNOSTICS=" + std::to_string(plugin.json_diagnostics) +
           ", this host with JSON_DIAGNOSTICS=" + std::to_string(host.json_diagnostics) +
           " (the json layout differs); rebuild the plugin with the host's setting";
  const std::string plugin_ns = text(plugin.json_namespace), host_ns = text(host.json_namespace);
  if (!plugin_ns.empty() && !host_ns.empty() && plugin_ns != host_ns)  // ABI tags: other json options
    return "built with nlohmann-json namespace " + plugin_ns + ", this host with " + host_ns +
           " (the json options differ); rebuild the plugin with the host's settings";
  if (plugin.cxx_stdlib != host.cxx_stdlib)
    return std::string("built with ") + stdlib_name(plugin.cxx_stdlib) + ", this host with " + stdlib_name(host.cxx_stdlib) +
           " (std::string, shared_ptr and exceptions cross the plugin boundary)" + compilers(plugin, host);
  if (plugin.cxx_stdlib == IIF_STDLIB_LIBSTDCXX && plugin.cxx11_string_abi != host.cxx11_string_abi)
    return "built with _GLIBCXX_USE_CXX11_ABI=" + std::to_string(plugin.cxx11_string_abi) +
           ", this host with _GLIBCXX_USE_CXX11_ABI=" + std::to_string(host.cxx11_string_abi) +
           " (the std::string layouts differ)" + compilers(plugin, host);
  return "";
}

}  // namespace iif
