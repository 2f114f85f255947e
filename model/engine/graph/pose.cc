#include "model/engine/graph/pose.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "model/engine/detect/crop_geometry.h"
#include "model/engine/detect/gram_schmidt.h"
#include "model/engine/detect/keypoint_encoding.h"
#include "model/engine/detect/keypoint_sample.h"
#include "model/engine/graph/live_parts.h"
#include "model/engine/ops/activation.h"
#include "model/engine/ops/check.h"
#include "model/engine/ops/elementwise.h"

namespace dfgap::engine::graph {
namespace {

const float* f32(std::span<const Tensor> v, TensorId id) { return at(v, id).as<const float>(); }
float* out32(std::span<const Tensor> v, TensorId id) { return at(v, id).as<float>(); }

constexpr float kDepthBound = 3.0f;  // pose_net.DEPTH_BOUND: dz = 3 tanh(raw / 3)

constexpr int kClasses = 9;

struct Config {
  int keypoints = 0, geom_dim = 0, n_rbf = 0;
  float reference_depth = 0, rbf_sigma = 0;
  // pose.side_classes: whose rotation the side head may turn 180 deg about z (pose_net.py)
  std::array<bool, kClasses> side{};
  bool any_side = false;
};

Result<Config> read_config(const nlohmann::json& pose) {
  Config c;
  try {
    if (!pose.at("keypoints").get<bool>() || !pose.at("depth").get<bool>() ||
        pose.at("encoding").get<std::string>() != "sh" || !pose.at("class_input").get<bool>())
      return Error{"pose config: the engine runs the full pose net only (keypoints, depth, encoding \"sh\", class_input)"};
    c.keypoints = pose.at("num_keypoints").get<int>();
    c.geom_dim = pose.at("geom_dim").get<int>();
    c.n_rbf = pose.at("n_rbf").get<int>();
    c.reference_depth = pose.at("reference_depth").get<float>();
    c.rbf_sigma = pose.at("rbf_sigma").get<float>();
    if (pose.contains("side_classes")) {
      for (const nlohmann::json& k : pose.at("side_classes")) {
        const int cls = k.get<int>();
        if (cls < 0 || cls >= kClasses)
          return Error{"pose config: side_classes holds " + std::to_string(cls) + ", not a class 0..8"};
        c.side[static_cast<size_t>(cls)] = true;
        c.any_side = true;
      }
    }
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("pose config: ") + e.what()};
  }
  if (c.keypoints < 1 || c.geom_dim < 1 || c.n_rbf < 1 || !(c.reference_depth > 0) || !(c.rbf_sigma > 0))
    return Error{"pose config: num_keypoints, geom_dim, n_rbf, reference_depth and rbf_sigma must be positive"};
  return c;
}

// Linear, then GELU in place (the reference's nn.Sequential(Linear, GELU) as modules i, i + 1).
Result<TensorId> linear_gelu(LiveLayers& l, const std::string& seq, int i, TensorId x) {
  Result<TensorId> y = l.linear(seq + "." + std::to_string(i), x);
  if (y) l.gelu(seq + "." + std::to_string(i + 1), *y);
  return y;
}

// pose_net.mlp: Linear, GELU, Linear, GELU, Linear.
Result<TensorId> mlp(LiveLayers& l, const std::string& seq, TensorId x) {
  Result<TensorId> h = linear_gelu(l, seq, 0, x);
  if (!h) return h;
  h = linear_gelu(l, seq, 2, *h);
  if (!h) return h;
  return l.linear(seq + ".4", *h);
}

// The first step: the live count and the live parts' classes are the frame's inputs the later
// steps index with.
void check_inputs(LiveLayers& l, const PoseInputs& in, int64_t classes) {
  const int max = l.max_parts;
  l.graph().step("pose.inputs", {in.count, in.classes}, {}, [=](std::span<const Tensor> v) -> Status {
    const int32_t n = *at(v, in.count).as<const int32_t>();
    if (n < 0 || n > max) return Error{"part count " + std::to_string(n) + " outside 0.." + std::to_string(max)};
    const int32_t* cls = at(v, in.classes).as<const int32_t>();
    for (int32_t p = 0; p < n; ++p)
      if (cls[p] < 0 || cls[p] >= classes)
        return Error{"part " + std::to_string(p) + ": class " + std::to_string(cls[p]) + " outside 0.." +
                     std::to_string(classes - 1)};
    return Status::Ok();
  });
}

// g = geom_out(geom_in(g0, g1, log g2, log g3) + class_embed[class]), the geometry half of F_k.
Result<TensorId> geometry_feature(LiveLayers& l, const PoseInputs& in, const Tensor& table) {
  GraphBuilder& b = l.graph();
  const TensorId gin = b.tensor("pose.geometry_input", Shape{l.max_parts, 4});
  l.step("pose.geometry_input", {in.geometry}, {gin}, nullptr, [=](std::span<const Tensor> v, int parts) {
    const float* g = f32(v, in.geometry);
    float* o = out32(v, gin);
    for (int i = 0; i < parts; ++i) {
      o[4 * i] = g[4 * i];
      o[4 * i + 1] = g[4 * i + 1];
      o[4 * i + 2] = std::log(g[4 * i + 2]);
      o[4 * i + 3] = std::log(g[4 * i + 3]);
    }
    return Status::Ok();
  });
  Result<TensorId> g = l.linear("pose.geom_in", gin);
  if (!g) return g;
  const int64_t d = table.shape[1];
  if (b.shape(*g)[1] != d) return Error{"pose.class_embed.weight: not " + std::to_string(b.shape(*g)[1]) + " wide"};
  const TensorId gid = *g;
  const float* rows = table.as<const float>();
  l.step("pose.class_embed", {in.classes, gid}, {gid}, nullptr, [=](std::span<const Tensor> v, int parts) {
    const int32_t* cls = at(v, in.classes).as<const int32_t>();
    float* o = out32(v, gid);
    for (int p = 0; p < parts; ++p)
      for (int64_t i = 0; i < d; ++i) o[p * d + i] += rows[int64_t{cls[p]} * d + i];
    return Status::Ok();
  });
  l.gelu("pose.geom_out.0", gid);
  return linear_gelu(l, "pose.geom_out", 1, gid);
}

}  // namespace

Result<PoseOutputs> add_pose(Layers& layers, const nlohmann::json& pose, int max_parts, const PoseInputs& in) {
  Result<Config> c = read_config(pose);
  if (!c) return c.error();
  GraphBuilder& b = layers.graph;
  const int64_t P = max_parts, N = c->keypoints;
  if (max_parts < 1) return Error{"pose: max_parts must be at least 1"};
  if (!(b.shape(in.geometry) == Shape{P, 4}) || !(b.shape(in.classes) == Shape{P}) || !(b.shape(in.count) == Shape{1}))
    return Error{"pose inputs: geometry [" + std::to_string(P) + ", 4], classes [" + std::to_string(P) +
                 "] and count [1] expected"};
  LiveLayers l{layers, in.count, max_parts};
  Result<Tensor> table = l.weight("pose.class_embed.weight");
  if (!table) return table.error();
  if (table->shape.rank != 2) return Error{"pose.class_embed.weight: not a table"};
  check_inputs(l, in, table->shape[0]);

  PoseOutputs out;
  Result<VitOutputs> vit = add_vit(l, pose, in.crops);
  if (!vit) return vit.error();
  out.vit = *vit;
  const int64_t D = vit->dim, T = 1 + int64_t{vit->grid} * vit->grid, grid = vit->grid;
  const TensorId tokens = vit->tokens;

  Result<TensorId> geom = geometry_feature(l, in, *table);
  if (!geom) return geom.error();
  const int64_t G = b.shape(*geom)[1];
  const TensorId global = b.tensor("pose.global_feature", Shape{P, D + G});
  const TensorId gf = *geom;
  l.step("pose.global_feature", {tokens, gf}, {global}, nullptr, [=](std::span<const Tensor> v, int parts) {
    const float *t = f32(v, tokens), *g = f32(v, gf);
    float* o = out32(v, global);
    for (int p = 0; p < parts; ++p) {
      for (int64_t i = 0; i < D; ++i) o[p * (D + G) + i] = t[p * T * D + i];
      for (int64_t i = 0; i < G; ++i) o[p * (D + G) + D + i] = g[p * G + i];
    }
    return Status::Ok();
  });

  // Keypoints: sigmoid(kp_head(F_k)) as (N, 2).
  Result<TensorId> kp_raw = linear_gelu(l, "pose.kp_head", 0, global);
  if (!kp_raw) return kp_raw.error();
  kp_raw = l.linear("pose.kp_head.2", *kp_raw);
  if (!kp_raw) return kp_raw.error();
  if (b.shape(*kp_raw)[1] != 2 * N) return Error{"pose.kp_head.2: not " + std::to_string(2 * N) + " outputs"};
  out.keypoints = b.tensor("pose.keypoints", Shape{P, N, 2});
  {
    const TensorId raw = *kp_raw, kp = out.keypoints;
    auto run = [=](std::span<const Tensor> v, int parts) {
      Tensor o = leading(at(v, kp), parts);
      o.shape = Shape{parts, 2 * N};
      return ops::sigmoid_ref(leading(at(v, raw), parts), o);
    };
    l.step("pose.keypoints", {raw}, {kp}, l.check_f32({raw, kp}), run);
  }

  // Depth head input per keypoint: [patch features sampled at it, F_k, its crop position].
  const int64_t depth_in = D + D + G + 2;
  const TensorId samples = b.tensor("pose.keypoint_features", Shape{N, D});
  const TensorId dinput = b.tensor("pose.depth_head.input", Shape{P, N, depth_in});
  {
    const TensorId kp = out.keypoints;
    l.step("pose.depth_head.input", {tokens, kp, global}, {samples, dinput}, nullptr,
           [=](std::span<const Tensor> v, int parts) {
             float* s = out32(v, samples);
             float* o = out32(v, dinput);
             for (int p = 0; p < parts; ++p) {
               const float* points = f32(v, kp) + p * N * 2;
               detect::sample_map(f32(v, tokens) + p * T * D + D, static_cast<int>(grid), static_cast<int>(grid),
                                  static_cast<int>(D), points, static_cast<int>(N), s);
               const float* g = f32(v, global) + p * (D + G);
               for (int64_t k = 0; k < N; ++k) {
                 float* r = o + (p * N + k) * depth_in;
                 for (int64_t i = 0; i < D; ++i) r[i] = s[k * D + i];
                 for (int64_t i = 0; i < D + G; ++i) r[D + i] = g[i];
                 r[D + D + G] = points[2 * k];
                 r[D + D + G + 1] = points[2 * k + 1];
               }
             }
             return Status::Ok();
           });
  }
  Result<TensorId> dz = mlp(l, "pose.depth_head", dinput);
  if (!dz) return dz.error();
  if (b.shape(*dz)[2] != 1) return Error{"pose.depth_head.4: not one output"};

  // z = ref * exp(3 tanh(raw / 3)); P_i = z (x_n, y_n, 1) on the crop's camera plane.
  out.depths = b.tensor("pose.keypoint_depth", Shape{P, N});
  out.points = b.tensor("pose.points_3d", Shape{P, N, 3});
  {
    const TensorId raw = *dz, z = out.depths, pts = out.points, kp = out.keypoints, geo = in.geometry;
    const float ref = c->reference_depth;
    l.step("pose.points_3d", {raw, kp, geo}, {z, pts}, nullptr, [=](std::span<const Tensor> v, int parts) {
      float plane[2];
      for (int p = 0; p < parts; ++p) {
        const float* g = f32(v, geo) + 4 * p;
        const std::array<float, 4> geometry{g[0], g[1], g[2], g[3]};
        for (int64_t k = 0; k < N; ++k) {
          const int64_t i = p * N + k;
          const float depth = ref * std::exp(kDepthBound * std::tanh(f32(v, raw)[i] / kDepthBound));
          detect::crop_to_plane(f32(v, kp) + 2 * i, 1, geometry, plane);
          out32(v, z)[i] = depth;
          float* q = out32(v, pts) + 3 * i;
          q[0] = plane[0] * depth;
          q[1] = plane[1] * depth;
          q[2] = depth;
        }
      }
      return Status::Ok();
    });
  }

  // Encoding (eqs 15-20): w_rho(rbf(rho)) ++ w_sh(Y(theta, phi)) per keypoint.
  Result<Tensor> centers = l.weight("pose.encoding.centers");
  if (!centers) return centers.error();
  if (!(centers->shape == Shape{c->n_rbf})) return Error{"pose.encoding.centers: not n_rbf = " + std::to_string(c->n_rbf) + " centres"};
  const int64_t R = c->n_rbf;
  const TensorId rbf = b.tensor("pose.encoding.rbf", Shape{P, N, R});
  const TensorId sh = b.tensor("pose.encoding.sh", Shape{P, N, detect::kNumSh});
  {
    const TensorId pts = out.points;
    const float* cs = centers->as<const float>();
    const float sigma = c->rbf_sigma;
    l.step("pose.encoding.basis", {pts}, {rbf, sh}, nullptr, [=](std::span<const Tensor> v, int parts) {
      for (int64_t i = 0; i < int64_t{parts} * N; ++i) {
        const detect::Spherical s = detect::spherical_coordinates(f32(v, pts) + 3 * i);
        detect::rbf(s.rho, cs, static_cast<int>(R), sigma, out32(v, rbf) + i * R);
        detect::real_spherical_harmonics(s.theta, s.phi, out32(v, sh) + i * detect::kNumSh);
      }
      return Status::Ok();
    });
  }
  Result<TensorId> f_rho = l.linear("pose.encoding.w_rho", rbf);
  if (!f_rho) return f_rho.error();
  Result<TensorId> f_ang = l.linear("pose.encoding.w_sh", sh);
  if (!f_ang) return f_ang.error();
  const int64_t E = b.shape(*f_rho)[2] + b.shape(*f_ang)[2];
  out.encoding = b.tensor("pose.encoding", Shape{P, N * E});
  {
    const TensorId a = *f_rho, s = *f_ang, e = out.encoding;
    auto run = [=](std::span<const Tensor> v, int parts) {
      Tensor o = leading(at(v, e), parts);
      o.shape = Shape{parts, N, E};
      return ops::concat_channels_ref(leading(at(v, a), parts), leading(at(v, s), parts), o);
    };
    l.step("pose.encoding", {a, s}, {e}, [=](std::span<const Tensor> v, int parts) {
      Tensor o = at(v, e);
      o.shape = Shape{parts, N, E};
      return ops::check_concat(at(v, a), at(v, s), o);
    }, run);
  }
  Result<TensorId> enc = linear_gelu(l, "pose.enc_proj", 0, out.encoding);
  if (!enc) return enc.error();
  Result<TensorId> feat = l.concat("pose.branch_input", global, *enc);
  if (!feat) return feat.error();

  Result<TensorId> ax = mlp(l, "pose.x_branch", *feat);
  if (!ax) return ax.error();
  Result<TensorId> ay = mlp(l, "pose.y_branch", *feat);
  if (!ay) return ay.error();
  Result<TensorId> tr = mlp(l, "pose.t_branch", *feat);
  if (!tr) return tr.error();
  Result<TensorId> unc = linear_gelu(l, "pose.uncertainty", 0, *feat);
  if (!unc) return unc.error();
  unc = l.linear("pose.uncertainty.2", *unc);
  if (!unc) return unc.error();
  if (!(b.shape(*ax) == Shape{P, 3}) || !(b.shape(*ay) == Shape{P, 3}) || !(b.shape(*tr) == Shape{P, 3}) ||
      !(b.shape(*unc) == Shape{P, 2}))
    return Error{"pose branches: expected 3, 3, 3 and 2 outputs"};
  TensorId side_logit = in.classes;  // read only with side classes
  if (c->any_side) {
    Result<TensorId> s = mlp(l, "pose.side_head", *feat);
    if (!s) return s.error();
    if (!(b.shape(*s) == Shape{P, 1})) return Error{"pose.side_head: expected 1 output"};
    side_logit = *s;
  }

  out.rotation = b.tensor("pose.R", Shape{P, 3, 3});
  out.translation = b.tensor("pose.t", Shape{P, 3});
  out.log_var_rot = b.tensor("pose.log_var_rot", Shape{P});
  out.log_var_t = b.tensor("pose.log_var_t", Shape{P});
  {
    const TensorId x = *ax, y = *ay, t = *tr, u = *unc, geo = in.geometry, cls = in.classes, side = side_logit;
    const TensorId rot = out.rotation, trans = out.translation, lvr = out.log_var_rot, lvt = out.log_var_t;
    const float ref = c->reference_depth;
    const std::array<bool, kClasses> side_classes = c->side;
    const bool any_side = c->any_side;
    std::vector<TensorId> reads = {x, y, t, u, geo, cls};
    if (any_side) reads.push_back(side);
    l.step("pose.pose", reads, {rot, trans, lvr, lvt}, nullptr,
           [=](std::span<const Tensor> v, int parts) {
      for (int p = 0; p < parts; ++p) {
        float* r = out32(v, rot) + 9 * p;
        detect::gram_schmidt(f32(v, x) + 3 * p, f32(v, y) + 3 * p, r);
        const int32_t k = at(v, cls).as<const int32_t>()[p];  // checked to be 0..8 by pose.inputs
        if (any_side && k >= 0 && k < kClasses && side_classes[static_cast<size_t>(k)] && f32(v, side)[p] > 0.0f)
          for (int row = 0; row < 3; ++row) {  // R Rz(pi): the x and y columns turned
            r[3 * row] = -r[3 * row];
            r[3 * row + 1] = -r[3 * row + 1];
          }
        const float* g = f32(v, geo) + 4 * p;
        const std::array<float, 3> tp = detect::lift_translation(f32(v, t) + 3 * p, {g[0], g[1], g[2], g[3]}, ref);
        for (int i = 0; i < 3; ++i) out32(v, trans)[3 * p + i] = tp[static_cast<size_t>(i)];
        out32(v, lvr)[p] = f32(v, u)[2 * p];
        out32(v, lvt)[p] = f32(v, u)[2 * p + 1];
      }
      return Status::Ok();
    });
  }
  return out;
}

}  // namespace dfgap::engine::graph
