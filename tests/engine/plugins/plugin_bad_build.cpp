// A plugin whose build information differs from the host's in one respect, chosen at compile
// time (IIF_TEST_BAD_JSON / IIF_TEST_BAD_SDK / IIF_TEST_BAD_STDLIB): the host must refuse it
// naming both versions, without calling its entry point (which would register plugin.never).
#include <iif/plugin.h>
#include <iif/values.h>

extern "C" __attribute__((visibility("default"))) const iif_build_info* iif_plugin_build_info() {
  static const iif_build_info info = [] {
    iif_build_info b = iif::this_build_info();
#if defined(IIF_TEST_BAD_JSON)
    b.json_minor += 1;
    b.json_patch = 7;
#elif defined(IIF_TEST_BAD_SDK)
    b.sdk_minor += 1;
#elif defined(IIF_TEST_BAD_STDLIB)
    b.cxx_stdlib = IIF_STDLIB_LIBCXX;
#endif
    return b;
  }();
  return &info;
}

extern "C" __attribute__((visibility("default"))) uint32_t iif_plugin_entry(uint32_t, iif::Registry* r) {
  if (r)
    r->add_node({iif::NodeSchema("plugin.never", 1, "must not be registered").output("out", "Number"),
                 [](iif::NodeContext& ctx) { ctx.output("out", std::make_shared<iif::Number>(0.0)); }});
  return IIF_ABI_VERSION;
}
