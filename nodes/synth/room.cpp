#include "synth/room.h"

#include <stdexcept>

#include "core/rng.h"
#include "synth/mesh_builder.h"

namespace iif::synth {

RoomPreset preset_by_name(const std::string& name) {
  RoomPreset p;
  p.name = name;
  if (name == "tiny") {
    p.views = 4;
    p.width = 64;
    p.height = 48;
    p.spp = 16;
    p.max_depth = 3;
    p.gt_spp = 16;
  } else if (name == "demo") {
    p.views = 32;
    p.width = 160;
    p.height = 120;
    p.spp = 256;
    p.max_depth = 16;  // Russian roulette ends paths long before: the surface light field assumes all bounces
    p.gt_spp = 256;    // 16 x 16 stratified: 53 dB from the exact footprint average (synth_truth_spp_bench)
  } else if (name == "large") {
    p.views = 200;
    p.width = 640;
    p.height = 320;
    p.fov_x_deg = 90.0f;
    p.spp = 64;  // 200 x 640 x 320 pixels: ~2.6e9 paths, ~40 min on 2 cores (docs/synthetic-data.md)
    p.max_depth = 16;
    p.gt_spp = 64;  // 8 x 8 stratified: 45 dB from the exact footprint average, ~1.3 s per view
  } else {
    throw std::invalid_argument("unknown scene preset '" + name + "' (expected tiny, demo or large)");
  }
  return p;
}

std::vector<std::string> preset_names() { return {"tiny", "demo", "large"}; }

namespace {

// Seeded choices for one room, all drawn in a fixed order.
struct Dice {
  Pcg32 rng;
  float uniform(float a, float b) { return a + (b - a) * rng.uniform(); }
  float jitter(float amount) { return uniform(-amount, amount); }
  Vec3f tint(const Vec3f& c, float amount = 0.12f) {
    float v = uniform(1 - amount, 1 + amount);
    return {c.x * v * uniform(0.93f, 1.07f), c.y * v * uniform(0.93f, 1.07f), c.z * v * uniform(0.93f, 1.07f)};
  }
};

class RoomBuilder {
 public:
  explicit RoomBuilder(uint64_t seed) : dice_{Pcg32(seed, 0x5eed)} {}

  // Starts an object; returns its id.
  int32_t object(const std::string& name, PatternSpec spec) {
    spec.seed = dice_.rng.next_u32();
    spec.origin = {dice_.uniform(0, 10), dice_.uniform(0, 10), dice_.uniform(0, 10)};
    specs_.push_back(spec);
    return mesh_.begin_object(name);
  }
  void emit(const std::vector<uint32_t>& tris, const Vec3f& radiance) {
    for (uint32_t t : tris) {
      emitters_.triangles.push_back(t);
      emitters_.radiance.push_back(radiance);
    }
  }
  MeshBuilder& mesh() { return mesh_; }
  Dice& dice() { return dice_; }

  SynthRoom finish(const Vec3f& room_lo, const Vec3f& room_hi) {
    SynthRoom room;
    room.mesh = mesh_.take();
    room.room_lo = room_lo;
    room.room_hi = room_hi;
    room.objects.resize(room.mesh.num_objects());
    for (size_t o = 0; o < room.objects.size(); ++o) {
      room.objects[o].name = room.mesh.object_names[o];
      room.objects[o].lo = Vec3f(1e30f);
      room.objects[o].hi = Vec3f(-1e30f);
    }
    for (size_t t = 0; t < room.mesh.triangles.size(); ++t) {
      auto& info = room.objects[size_t(room.mesh.object_id[t])];
      for (uint32_t v : room.mesh.triangles[t]) {
        info.lo = vmin(info.lo, room.mesh.positions[v]);
        info.hi = vmax(info.hi, room.mesh.positions[v]);
      }
    }
    for (auto& info : room.objects)
      info.shell = info.name == "floor" || info.name == "ceiling" || info.name.rfind("wall_", 0) == 0;
    room.triangle_emission.assign(room.mesh.triangles.size(), Vec3f(0.0f));
    for (size_t i = 0; i < emitters_.triangles.size(); ++i) {
      uint32_t t = emitters_.triangles[i];
      room.triangle_emission[t] = emitters_.radiance[i];
      auto& info = room.objects[size_t(room.mesh.object_id[t])];
      info.emitter = true;
      info.emission = emitters_.radiance[i];
    }
    room.emitters = std::move(emitters_);
    room.materials = std::make_shared<ProceduralMaterials>(room.mesh, specs_);
    return room;
  }

 private:
  Dice dice_;
  MeshBuilder mesh_;
  std::vector<PatternSpec> specs_;
  Emitters emitters_;
};

PatternSpec pattern(Pattern type, Vec3f a, Vec3f b, Vec3f c, float scale, float rough, float rough_b,
                    float metallic = 0.0f) {
  PatternSpec s;
  s.type = type;
  s.color_a = a;
  s.color_b = b;
  s.color_c = c;
  s.scale = scale;
  s.roughness = rough;
  s.roughness_b = rough_b;
  s.metallic = metallic;
  return s;
}

}  // namespace

// Layout (z up, metres): the room spans x in [-W/2, W/2], y in [-D/2, D/2], z in [0, H].
// North wall at y = +D/2 (bookshelf), south wall at y = -D/2 (sofa, door), east x = +W/2
// (cabinet, plant), west x = -W/2 (tiles, picture). Furniture sits in fixed slots with a
// seeded jitter so that nothing intersects for any seed.
SynthRoom make_room(uint64_t seed) {
  RoomBuilder b(seed);
  Dice& d = b.dice();
  MeshBuilder& m = b.mesh();

  const float W = 6.0f + d.jitter(0.3f), D = 5.0f + d.jitter(0.25f), H = 2.8f + d.jitter(0.1f);
  const float x0 = -W / 2, x1 = W / 2, y0 = -D / 2, y1 = D / 2;

  // --- shell -------------------------------------------------------------------------------
  b.object("floor", pattern(Pattern::Planks, d.tint({0.55f, 0.36f, 0.2f}), d.tint({0.3f, 0.18f, 0.09f}),
                            {0.12f, 0.08f, 0.05f}, 0.16f, 0.35f, 0.55f));
  m.add_quad({x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0});
  b.object("ceiling", pattern(Pattern::Solid, d.tint({0.82f, 0.82f, 0.8f}, 0.05f), {}, {}, 0.5f, 0.9f, 0.9f));
  m.add_quad({x0, y0, H}, {x0, y1, H}, {x1, y1, H}, {x1, y0, H});
  b.object("wall_north", pattern(Pattern::Stripes, d.tint({0.7f, 0.62f, 0.45f}), d.tint({0.45f, 0.55f, 0.5f}),
                                 {0.85f, 0.82f, 0.75f}, 0.18f, 0.8f, 0.6f));
  m.add_quad({x0, y1, 0}, {x1, y1, 0}, {x1, y1, H}, {x0, y1, H});
  b.object("wall_south", pattern(Pattern::Marble, d.tint({0.62f, 0.66f, 0.72f}), d.tint({0.4f, 0.45f, 0.55f}),
                                 {}, 0.6f, 0.85f, 0.7f));
  m.add_quad({x0, y0, 0}, {x0, y0, H}, {x1, y0, H}, {x1, y0, 0});
  b.object("wall_east", pattern(Pattern::Print, d.tint({0.65f, 0.25f, 0.2f}), d.tint({0.2f, 0.4f, 0.6f}),
                                d.tint({0.75f, 0.6f, 0.2f}), 0.14f, 0.85f, 0.85f));
  m.add_quad({x1, y0, 0}, {x1, y0, H}, {x1, y1, H}, {x1, y1, 0});
  b.object("wall_west", pattern(Pattern::Tiles, d.tint({0.78f, 0.8f, 0.76f}), d.tint({0.45f, 0.6f, 0.62f}),
                                {0.3f, 0.3f, 0.28f}, 0.15f, 0.18f, 0.9f));
  m.add_quad({x0, y0, 0}, {x0, y1, 0}, {x0, y1, H}, {x0, y0, H});

  // --- lights ------------------------------------------------------------------------------
  const Vec3f panel_le = Vec3f(11.0f, 10.5f, 9.6f) * d.uniform(0.9f, 1.1f);
  for (int i = 0; i < 2; ++i) {
    float cx = (i == 0 ? -1.1f : 1.1f) + d.jitter(0.15f), cy = d.jitter(0.3f);
    b.object("ceiling_panel_" + std::to_string(i),
             pattern(Pattern::Solid, {0.85f, 0.85f, 0.85f}, {}, {}, 0.5f, 0.9f, 0.9f));
    Vec3f lo{cx - 0.5f, cy - 0.3f, H - 0.03f}, hi{cx + 0.5f, cy + 0.3f, H};
    m.add_box(lo, hi, kAllFaces & ~kZNeg & ~kZPos);
    b.emit(m.add_box_face(lo, hi, kZNeg), panel_le);
  }

  // --- floor lamp (south-west corner): metal pole + emitting shade --------------------------
  {
    Vec3f base{x0 + 0.45f + d.jitter(0.05f), y0 + 0.45f + d.jitter(0.05f), 0};
    b.object("lamp_pole", pattern(Pattern::Solid, {0.75f, 0.75f, 0.78f}, {}, {}, 0.5f, 0.3f, 0.3f, 1.0f));
    m.add_cylinder(base, 0.14f, 0.03f, 16, false, true);
    m.add_cylinder(base + Vec3f(0, 0, 0.03f), 0.02f, 1.35f, 8, false, false);
    b.object("lamp_shade", pattern(Pattern::Solid, {0.9f, 0.85f, 0.7f}, {}, {}, 0.5f, 1.0f, 1.0f));
    b.emit(m.add_cylinder(base + Vec3f(0, 0, 1.38f), 0.2f, 0.28f, 16, true, true),
           Vec3f(7.0f, 5.6f, 3.6f) * d.uniform(0.9f, 1.1f));
  }

  // --- rug and table group (room centre) ---------------------------------------------------
  const float tx = -0.3f + d.jitter(0.2f), ty = 0.1f + d.jitter(0.2f);
  b.object("rug", pattern(Pattern::Print, d.tint({0.6f, 0.15f, 0.15f}), d.tint({0.15f, 0.3f, 0.55f}),
                          d.tint({0.85f, 0.7f, 0.3f}), 0.12f, 0.95f, 0.95f));
  m.add_box({tx - 1.2f, ty - 0.85f, 0}, {tx + 1.2f, ty + 0.85f, 0.012f}, kNoBottom);
  const float table_h = 0.75f;
  b.object("table", pattern(Pattern::Wood, d.tint({0.62f, 0.42f, 0.24f}), d.tint({0.38f, 0.22f, 0.12f}), {}, 0.5f,
                            0.3f, 0.5f));
  m.add_box({tx - 0.7f, ty - 0.4f, table_h - 0.04f}, {tx + 0.7f, ty + 0.4f, table_h});
  for (float sx : {-1.0f, 1.0f})
    for (float sy : {-1.0f, 1.0f}) {
      Vec3f c{tx + sx * 0.62f, ty + sy * 0.32f, 0};
      m.add_box(c - Vec3f(0.03f, 0.03f, -0.012f), c + Vec3f(0.03f, 0.03f, table_h - 0.04f), kNoBottom & ~kZPos);
    }
  // Glossy dielectric vase: low roughness, metallic 0.
  b.object("glossy_vase", pattern(Pattern::Stripes, d.tint({0.1f, 0.2f, 0.55f}), d.tint({0.08f, 0.12f, 0.3f}),
                                  {0.8f, 0.8f, 0.85f}, 0.06f, 0.06f, 0.06f));
  m.add_cylinder({tx - 0.35f, ty + 0.1f, table_h}, 0.08f, 0.32f, 24, false, true);
  // Metallic sphere (gold).
  b.object("metal_sphere", pattern(Pattern::Solid, d.tint({0.95f, 0.75f, 0.35f}, 0.04f), {}, {}, 0.5f, 0.22f,
                                   0.22f, 1.0f));
  m.add_sphere({tx + 0.3f, ty - 0.05f, table_h + 0.11f}, 0.11f, 12, 20);
  // Glossy ceramic bowl stand-in (box) with a checker print.
  b.object("tray", pattern(Pattern::Checker, d.tint({0.85f, 0.85f, 0.8f}), d.tint({0.2f, 0.2f, 0.25f}), {}, 0.05f,
                           0.15f, 0.15f));
  m.add_box({tx - 0.15f, ty - 0.3f, table_h}, {tx + 0.12f, ty - 0.12f, table_h + 0.03f}, kNoBottom);

  // Two chairs either side of the table.
  for (int i = 0; i < 2; ++i) {
    float s = i == 0 ? -1.0f : 1.0f;
    float cx = tx + s * 0.95f, cy = ty + d.jitter(0.1f);
    Vec3f colour = d.tint(i == 0 ? Vec3f(0.7f, 0.3f, 0.15f) : Vec3f(0.2f, 0.45f, 0.3f));
    b.object("chair_" + std::to_string(i), pattern(Pattern::Solid, colour, {}, {}, 0.5f, 0.45f, 0.45f));
    m.add_box({cx - 0.22f, cy - 0.22f, 0.44f}, {cx + 0.22f, cy + 0.22f, 0.48f});
    for (float sx : {-1.0f, 1.0f})
      for (float sy : {-1.0f, 1.0f}) {
        Vec3f c{cx + sx * 0.18f, cy + sy * 0.18f, 0};
        m.add_box(c - Vec3f(0.02f, 0.02f, -0.012f), c + Vec3f(0.02f, 0.02f, 0.44f), kNoBottom & ~kZPos);
      }
    float bx = cx + s * 0.2f;  // backrest on the far side from the table
    m.add_box({bx - 0.02f, cy - 0.22f, 0.48f}, {bx + 0.02f, cy + 0.22f, 0.95f}, kNoBottom);
  }

  // --- bookshelf against the north wall ------------------------------------------------------
  {
    const float sx = -1.4f + d.jitter(0.2f), depth = 0.34f, width = 1.3f, height = 1.85f;
    const float yb = y1 - depth, yf = y1;
    b.object("bookshelf", pattern(Pattern::Planks, d.tint({0.42f, 0.3f, 0.22f}), d.tint({0.3f, 0.2f, 0.14f}),
                                  {0.15f, 0.1f, 0.07f}, 0.08f, 0.5f, 0.6f));
    m.add_box({sx, yb, 0}, {sx + 0.03f, yf, height}, kNoBottom & ~kYPos);
    m.add_box({sx + width - 0.03f, yb, 0}, {sx + width, yf, height}, kNoBottom & ~kYPos);
    const float shelf_z[4] = {0.05f, 0.55f, 1.05f, 1.55f};
    for (float z : shelf_z) m.add_box({sx + 0.03f, yb, z}, {sx + width - 0.03f, yf, z + 0.03f}, kAllFaces & ~kYPos);
    m.add_box({sx, yb, height}, {sx + width, yf, height + 0.03f}, kAllFaces & ~kYPos);
    // Three rows of books, one object each.
    const Vec3f book_colours[3][2] = {{{0.6f, 0.1f, 0.1f}, {0.15f, 0.25f, 0.5f}},
                                      {{0.2f, 0.45f, 0.2f}, {0.75f, 0.6f, 0.2f}},
                                      {{0.4f, 0.15f, 0.45f}, {0.8f, 0.75f, 0.65f}}};
    for (int row = 0; row < 3; ++row) {
      b.object("books_" + std::to_string(row),
               pattern(Pattern::Stripes, d.tint(book_colours[row][0]), d.tint(book_colours[row][1]),
                       {0.85f, 0.8f, 0.6f}, 0.05f + 0.01f * float(row), 0.6f, 0.4f));
      float z = shelf_z[row] + 0.03f, x = sx + 0.06f;
      while (x < sx + width - 0.2f) {
        float w = d.uniform(0.025f, 0.06f), h = d.uniform(0.22f, 0.38f), dd = d.uniform(0.18f, 0.26f);
        m.add_box({x, yf - 0.02f - dd, z}, {x + w, yf - 0.02f, z + h}, kNoBottom);
        x += w + 0.003f;
      }
    }
  }

  // --- sofa against the south wall -------------------------------------------------------
  {
    const float cx = -0.2f + d.jitter(0.15f), w = 1.9f;
    b.object("sofa", pattern(Pattern::Tiles, d.tint({0.35f, 0.38f, 0.5f}), d.tint({0.28f, 0.3f, 0.42f}),
                             {0.2f, 0.2f, 0.28f}, 0.07f, 0.9f, 0.95f));
    m.add_box({cx - w / 2, y0, 0}, {cx + w / 2, y0 + 0.85f, 0.42f}, kNoBottom & ~kYNeg);
    m.add_box({cx - w / 2, y0, 0.42f}, {cx + w / 2, y0 + 0.22f, 0.85f}, kAllFaces & ~kYNeg);
    m.add_box({cx - w / 2, y0 + 0.22f, 0.42f}, {cx - w / 2 + 0.18f, y0 + 0.85f, 0.62f});
    m.add_box({cx + w / 2 - 0.18f, y0 + 0.22f, 0.42f}, {cx + w / 2, y0 + 0.85f, 0.62f});
    b.object("cushion", pattern(Pattern::Checker, d.tint({0.85f, 0.7f, 0.25f}), d.tint({0.7f, 0.35f, 0.15f}), {},
                                0.06f, 0.95f, 0.95f));
    m.add_box({cx - 0.55f, y0 + 0.25f, 0.42f}, {cx - 0.1f, y0 + 0.4f, 0.8f}, kNoBottom);
  }

  // --- door on the south wall (east part) and two pictures ------------------------------------
  b.object("door", pattern(Pattern::Planks, d.tint({0.65f, 0.5f, 0.35f}), d.tint({0.5f, 0.36f, 0.24f}),
                           {0.2f, 0.14f, 0.1f}, 0.2f, 0.4f, 0.5f));
  {
    float cx = x1 - 0.9f + d.jitter(0.1f);
    m.add_box({cx - 0.45f, y0, 0}, {cx + 0.45f, y0 + 0.03f, 2.05f}, kNoBottom & ~kYNeg);
  }
  b.object("picture_west", pattern(Pattern::Print, d.tint({0.9f, 0.55f, 0.1f}), d.tint({0.1f, 0.5f, 0.45f}),
                                   d.tint({0.55f, 0.1f, 0.35f}), 0.09f, 0.3f, 0.3f));
  {
    float cy = d.jitter(0.4f), cz = 1.6f;
    m.add_box({x0, cy - 0.5f, cz - 0.35f}, {x0 + 0.025f, cy + 0.5f, cz + 0.35f}, kAllFaces & ~kXNeg);
  }
  b.object("picture_north", pattern(Pattern::Marble, d.tint({0.8f, 0.8f, 0.85f}), d.tint({0.15f, 0.15f, 0.2f}),
                                    {}, 0.15f, 0.25f, 0.3f));
  {
    float cx = 1.3f + d.jitter(0.3f), cz = 1.55f;
    m.add_box({cx - 0.4f, y1 - 0.025f, cz - 0.3f}, {cx + 0.4f, y1, cz + 0.3f}, kAllFaces & ~kYPos);
  }

  // --- east side: cabinet, plant, metal bin, cardboard box -------------------------------------
  {
    const float cy = 0.6f + d.jitter(0.15f);
    b.object("cabinet", pattern(Pattern::Tiles, d.tint({0.85f, 0.85f, 0.82f}), d.tint({0.7f, 0.72f, 0.7f}),
                                {0.25f, 0.25f, 0.25f}, 0.3f, 0.35f, 0.6f));
    m.add_box({x1 - 0.5f, cy - 0.55f, 0}, {x1, cy + 0.55f, 0.9f}, kNoBottom & ~kXPos);
    b.object("cabinet_top", pattern(Pattern::Marble, d.tint({0.9f, 0.88f, 0.85f}), d.tint({0.35f, 0.35f, 0.38f}),
                                    {}, 0.2f, 0.12f, 0.2f));
    m.add_box({x1 - 0.52f, cy - 0.57f, 0.9f}, {x1, cy + 0.57f, 0.93f}, kAllFaces & ~kXPos);
    b.object("metal_kettle", pattern(Pattern::Solid, d.tint({0.8f, 0.8f, 0.82f}, 0.04f), {}, {}, 0.5f, 0.12f,
                                     0.12f, 1.0f));
    m.add_cylinder({x1 - 0.25f, cy + 0.25f, 0.93f}, 0.09f, 0.2f, 20, false, true);
    b.object("plant_pot", pattern(Pattern::Stripes, d.tint({0.8f, 0.45f, 0.3f}), d.tint({0.55f, 0.28f, 0.18f}),
                                  {0.9f, 0.9f, 0.85f}, 0.05f, 0.1f, 0.1f));
    Vec3f pot{x1 - 0.4f, y1 - 0.45f, 0};
    m.add_cylinder(pot, 0.18f, 0.4f, 20, false, true);
    b.object("plant", pattern(Pattern::Marble, d.tint({0.15f, 0.4f, 0.12f}), d.tint({0.3f, 0.55f, 0.15f}), {},
                              0.08f, 0.6f, 0.5f));
    m.add_sphere(pot + Vec3f(0, 0, 0.7f), 0.32f, 10, 16);
    b.object("metal_bin", pattern(Pattern::Solid, d.tint({0.95f, 0.6f, 0.45f}, 0.04f), {}, {}, 0.5f, 0.35f,
                                  0.35f, 1.0f));
    m.add_cylinder({x1 - 0.3f, cy - 1.05f, 0}, 0.15f, 0.38f, 20, false, true);
    b.object("cardboard_box", pattern(Pattern::Wood, d.tint({0.6f, 0.45f, 0.28f}), d.tint({0.5f, 0.36f, 0.22f}),
                                      {}, 0.8f, 0.85f, 0.9f));
    m.add_box({x0 + 0.9f, y1 - 0.9f, 0}, {x0 + 1.4f, y1 - 0.45f, 0.35f}, kNoBottom);
  }

  return b.finish({x0, y0, 0}, {x1, y1, H});
}

}  // namespace iif::synth
