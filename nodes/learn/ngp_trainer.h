// NGP distribution matching (docs/method.md §4–5): trains the neural field, the per-(segment,
// candidate) affine transforms and the assignment logits jointly with Adam, on batches of jittered
// training rays.
//
// Per valid ray (segment s, pixel p, surface point x):
//   x̄_k      = clamp(T_{s,k}(candidate_k(p)))                          k = 1..K
//   p_ref     = Laplace(Σ_k softmax(z_s/τ_logit)_k x̄_k, median_k |x̄_k − μ_ref| ∨ 0.01)
//   p_pred    = heads(MLP(hash_grid(cube(x))))
//   L_data    = mean over rays and 5 channels of KL(p_ref ‖ p_pred)
//   L_label   = mean over rays and 3 groups of −Σ_k q_k log softmax(z/τ_logit)_k,
//               q = stopgrad softmax(−e/τ_err), e_k = L1(μ_pred, x̄_k)
//   R         = mean over (ray, candidate) pairs of R_a + R_r + R_m
//   L         = w_data L_data + w_label L_label + w_reg R
//
// Parallel layout of one step (docs/fusion-training.md): the batch is cut into a fixed number of
// contiguous slots (a function of the thread count only); each slot runs grid encode, MLP and
// loss forward/backward in blocks of 64 rays and owns its MLP / transform gradient buffers,
// which are reduced in slot order. The table gradient is scattered level by level (one task per
// level, rays in batch order). Hence: deterministic for a fixed seed and thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"
#include "fusion/alignment.h"
#include "learn/adam.h"
#include "learn/ngp_model.h"

namespace iif {

// Defaults are the published values (docs/method.md §5); fusion.ngp_match declares its parameter
// defaults from them (iif/param_binding.h), except batch and tau_interval (the budget rule).
struct NgpTrainConfig {
  HashGridConfig grid;
  int epochs = 10;
  int batch = 65536;
  float lr = 1e-2f;
  int lr_halving_epochs = 2;  // lr x0.5 every this many epochs
  // The transforms' and logits' learning rate as a multiple of `lr` (1 = docs/method.md §5.5: one
  // Adam learning rate for everything). Lets the field take larger steps than the alignment, whose
  // parameters are few and shared by thousands of rays each (docs/fusion-training.md).
  float alignment_lr_ratio = 1.0f;
  AdamConfig adam;
  float w_data = 1.0f, w_label = 1.0f, w_reg = 100.0f;
  float tau_logit = 1.0f, tau_err = 1.0f;  // initial temperatures
  float tau_decay = 0.85f;                 // multiplied every tau_interval steps
  int tau_interval = 100;
  float tau_floor = 1e-3f;
  bool learn_alignment = true;  // false: transforms and logits stay at their initial values
  // false: the transforms stay at their initial values (a closed-form consensus init, say) while
  // the logits still learn; only meaningful with learn_alignment.
  bool learn_transforms = true;
  // true (published): the roughness and metallic transforms learn with the albedo's. Our default
  // false keeps them at their initial values (the consensus init): learned, they push candidates
  // that reach the [0.02, 1] clamp onto it, where a clamped candidate is noise-free and wins the
  // label term, and rough surfaces fuse at ~1 (docs/method.md §5.6; docs/fusion-training.md,
  // "Scalar transforms and the clamp").
  bool learn_scalar_transforms = false;
  // What the regulariser R pulls the transforms toward: false = identity (docs/method.md §3.2);
  // true = their initial values (e.g. the closed-form consensus init), i.e. R of T - T0 + identity.
  bool reg_to_init = false;
  bool lazy_grid_adam = false;  // SparseAdam semantics on the hash table (docs: measured vs dense)
  bool sort_batch = true;       // Morton-order each batch (cache locality; the loss is a mean)
  // Sub-pixel rays per training pixel (docs/fusion-training.md, "Footprint-averaged prediction").
  // 1 = docs/method.md §5.2: one jittered ray, the loss at its hit point. F > 1: F stratified
  // jittered rays, the pixel's prediction is the mean of their heads (what an evaluation render
  // averages), so the field is fitted to the texture *before* the pixel's box filter, not after it.
  int footprint_samples = 1;
  uint64_t seed = 0;
  int slots = 0;  // gradient slots; 0 = 2 x the TBB arena's concurrency
};

// A request for one jittered training ray: image position (u, v) in pixels of view `view`.
struct RayRequest {
  uint32_t view = 0, pixel = 0;
  float u = 0, v = 0;
};
struct RayHit {
  Vec3f position;
  int32_t object = -1;  // -1: unknown (not checked)
  bool valid = false;
};
// Casts n rays (e.g. through RayScene); called from the training thread, may parallelise inside.
using RaySampler = std::function<void(const RayRequest* req, size_t n, RayHit* out)>;

struct NgpProblem {
  int K = 0;
  struct View {
    int width = 0, height = 0;
    const int32_t* segment = nullptr;    // [H*W] segment index, -1 = background
    const uint8_t* candidates = nullptr; // [K][H][W][5]
  };
  std::vector<View> views;
  std::vector<int32_t> segment_object;  // per segment; a ray whose hit object differs is masked
  struct Pixel {
    uint32_t view = 0, pixel = 0;
  };
  std::vector<Pixel> pixels;  // training pixels (valid at the pixel centre)
  SceneCube cube;
  RaySampler sampler;
  size_t num_segments() const { return segment_object.size(); }
};

// A sampled training ray.
struct TrainingRay {
  uint32_t view = 0, pixel = 0;
  Vec3f position;  // world space
  bool valid = false;
};

struct LossTerms {
  double total = 0, data = 0, label = 0, reg = 0;
  size_t rays = 0, masked = 0;
};

struct EpochReport {
  int epoch = 0, epochs = 0;
  int64_t step = 0;
  LossTerms loss;  // mean over the epoch's steps
  float lr = 0, tau_logit = 0, tau_err = 0;
  double seconds = 0;  // since training started
};

class NgpTrainer {
 public:
  struct Gradients {
    std::vector<float> grid, mlp, albedo, roughness, metallic, logits;
  };

  // `initial` must have S = problem.num_segments() and K = problem.K; non-finite transform or
  // logit values are replaced by identity / 0 and counted (sanitised_parameters()).
  NgpTrainer(const NgpProblem& problem, const NgpTrainConfig& config, Alignment initial);

  // The full schedule. on_epoch is called after every epoch; should_stop is polled every step.
  void train(const std::function<void(const EpochReport&)>& on_epoch = {},
             const std::function<bool()>& should_stop = {});

  // Loss (and, with grads, the gradient of L w.r.t. every parameter) on given rays at the given
  // temperatures; no update. grads are overwritten. Used by train() and by the tests.
  // n must be a multiple of F = config.footprint_samples: rays [gF, gF + F) are the sub-rays of
  // one training pixel (same view and pixel); LossTerms::rays counts pixels with a valid sub-ray.
  LossTerms evaluate(const TrainingRay* rays, size_t n, float tau_logit, float tau_err, Gradients* grads);

  // One Adam step on the given rays (gradient from evaluate()).
  LossTerms step(const TrainingRay* rays, size_t n, float lr, float tau_logit, float tau_err);

  NgpModel& model() { return model_; }
  const NgpModel& model() const { return model_; }
  Alignment& alignment() { return align_; }
  const Alignment& alignment() const { return align_; }
  const NgpTrainConfig& config() const { return config_; }
  int64_t steps_taken() const { return t_; }
  size_t sanitised_parameters() const { return sanitised_; }
  size_t masked_rays() const { return masked_total_; }  // rays that missed / hit another object
  double rays_per_second() const { return rays_per_second_; }
  double train_seconds() const { return train_seconds_; }
  LossTerms last_epoch_loss() const { return last_epoch_; }
  // Wall time spent in the parts of a step, summed over all steps (for the benchmark).
  struct Timing {
    double rays = 0;           // encode + MLP + losses, forward and backward, per slot
    double reduce = 0;         // slot reductions + regulariser
    double grid_backward = 0;  // table gradient scatter
    double adam = 0;           // all optimiser updates
  };
  const Timing& timing() const { return timing_; }

  // Jittered rays for the given pixels, F per pixel (what train() feeds step()); Morton-sorted
  // by pixel group when configured.
  void sample_batch(const NgpProblem::Pixel* pixels, size_t n, int epoch, int64_t step,
                    std::vector<TrainingRay>& out);

  // Temperature and learning rate at a given step / epoch of the schedule.
  static float temperature(const NgpTrainConfig& c, float tau0, int64_t step);
  static float learning_rate(const NgpTrainConfig& c, int epoch);

 private:
  struct Slot;
  // Loss and gradient into grads_ (which must be zero on entry; the MLP part is overwritten).
  LossTerms forward_backward(const TrainingRay* rays, size_t n, float tau_logit, float tau_err);
  const NgpProblem& problem_;
  NgpTrainConfig config_;
  NgpModel model_;
  Alignment align_;
  std::optional<Alignment> reg_anchor_;  // the initial transforms when config.reg_to_init
  int S_ = 0, K_ = 0;
  Gradients grads_;
  AdamState adam_grid_, adam_mlp_, adam_albedo_, adam_rough_, adam_metal_, adam_logits_;
  std::vector<uint64_t> touched_;  // lazy Adam bitmap over the table
  std::vector<Slot> slots_;
  std::vector<float> dfeat_;  // [batch][grid dim]
  std::vector<Vec3f> xnorm_;
  // sample_batch's buffers, kept across steps: allocated afresh, a batch's megabytes were
  // zeroed and page-faulted again every step, on one thread.
  std::vector<RayRequest> batch_requests_;
  std::vector<RayHit> batch_hits_;
  std::vector<uint32_t> batch_keys_;
  std::vector<TrainingRay> batch_sorted_;
  std::vector<int32_t> seg_total_;  // per segment, valid rays of the batch (zero between steps)
  int64_t t_ = 0;
  int footprint_ = 1;
  size_t sanitised_ = 0, masked_total_ = 0;
  double rays_per_second_ = 0, train_seconds_ = 0;
  LossTerms last_epoch_;
  Timing timing_;

 public:
  ~NgpTrainer();
};

// The permutation that orders `keys` ascending, equal keys in index order (what std::sort of
// (key, index) pairs gives): how sample_batch puts a batch in Morton order.
std::vector<uint32_t> stable_order_by_key(const std::vector<uint32_t>& keys);

}  // namespace iif
