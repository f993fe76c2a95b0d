// A test plugin built against the installed domain component (plugin_install_test.cmake): it
// refers to every out-of-line function that the headers of CameraResponse and MaterialMaps
// declare, so that loading it (dlopen RTLD_NOW binds every reference) fails with 'undefined
// symbol' when nodes/domain_sdk.json does not export one of them; and its node uses both values.
//   probe.domain_values (crf: CameraResponse) -> error (Number): the largest |f(f^-1(y)) - y| of
//     the response over a grid of y, and maps (MaterialMaps): one 8 x 4 view whose albedo is the
//     response applied to a horizontal ramp (the plugin makes and returns a MaterialMaps).
#include <iif/plugin.h>
#include <iif/values.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "fusion/material_maps.h"
#include "ipt/camera_response.h"
#include "ipt/values.h"

namespace {

// Taken, not called: each entry is a reference that the loader has to bind.
[[maybe_unused]] __attribute__((used)) const void* const kOutOfLine[] = {
    reinterpret_cast<const void*>(&iif::ipt::MonotoneCrf::gamma),
    reinterpret_cast<const void*>(&iif::ipt::MonotoneCrf::from_table),
    reinterpret_cast<const void*>(&iif::ipt::softplus),
    reinterpret_cast<const void*>(&iif::ipt::softplus_inverse),
    reinterpret_cast<const void*>(&iif::ViewMaps::zeros),
    reinterpret_cast<const void*>(&iif::MaterialMaps::deserialize),
};

void probe(iif::NodeContext& ctx) {
  auto crf = ctx.require<iif::ipt::CameraResponse>("crf");
  double error = 0;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i <= 100; ++i) {
      const float y = i / 100.0f;
      error = std::max(error, double(std::abs(crf->crf.apply(c, crf->crf.inverse(c, y)) - y)));
    }
  std::vector<double> u = crf->crf.params();  // set_params, derivative, knot, locate, backprop: bound
  iif::ipt::MonotoneCrf copy(crf->crf.intervals());
  copy.set_params(u);
  std::vector<double> grad_u(u.size(), 0.0);
  copy.backprop_values(std::vector<double>(3 * size_t(copy.intervals() + 1), 0.0), grad_u);
  int k;
  float t;
  copy.locate(copy.knot(1), k, t);
  ctx.metric("slope_mid_r", copy.derivative(0, 0.5f));
  ctx.metric("table_samples", double(crf->table(16).curve[0].size()));

  iif::ViewMaps view = iif::ViewMaps::zeros(8, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) view.albedo.at(x, y, c) = crf->crf.apply(c, x / 7.0f);
  ctx.output("error", std::make_shared<iif::Number>(error));
  ctx.output("maps", std::make_shared<iif::MaterialMaps>(std::vector<iif::ViewMaps>{std::move(view)}));
}

}  // namespace

IIF_PLUGIN(registry) {
  registry.add_node({iif::NodeSchema("probe.domain_values", 1, "a CameraResponse read, a MaterialMaps made")
                         .input("crf", "CameraResponse")
                         .output("error", "Number")
                         .output("maps", "MaterialMaps"),
                     probe});
}
