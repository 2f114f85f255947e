#include "dataset/synth/shading.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace dfgap::synth {
namespace {

float hash3(int x, int y, int z, uint32_t seed) {
  uint64_t h = mix64((static_cast<uint64_t>(static_cast<uint32_t>(x)) << 32) ^ static_cast<uint32_t>(y));
  h = mix64(h ^ (static_cast<uint64_t>(static_cast<uint32_t>(z)) << 21) ^ seed);
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

float smooth(float t) { return t * t * (3 - 2 * t); }

// Value noise in [0, 1) on the integer lattice, trilinearly blended with a smoothstep.
float value_noise(const Eigen::Vector3f& p, uint32_t seed) {
  const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
  const float tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  float c[2][2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) c[dz][dy][dx] = hash3(ix + dx, iy + dy, iz + dz, seed);
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float y0 = lerp(lerp(c[0][0][0], c[0][0][1], tx), lerp(c[0][1][0], c[0][1][1], tx), ty);
  const float y1 = lerp(lerp(c[1][0][0], c[1][0][1], tx), lerp(c[1][1][0], c[1][1][1], tx), ty);
  return lerp(y0, y1, tz);
}

float fbm(Eigen::Vector3f p, uint32_t seed, int octaves) {
  float sum = 0, amp = 0.5f, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(p, seed + static_cast<uint32_t>(o) * 101u);
    norm += amp;
    amp *= 0.5f;
    p *= 2.03f;
  }
  return sum / norm;
}

Eigen::Vector3f color_from(Rng& rng, float lo, float hi) {
  return {static_cast<float>(rng.uniform(lo, hi)), static_cast<float>(rng.uniform(lo, hi)),
          static_cast<float>(rng.uniform(lo, hi))};
}

Eigen::Vector3f random_axis(Rng& rng) {
  const int k = rng.integer(0, 2);
  Eigen::Vector3f a = Eigen::Vector3f::Zero();
  a[k] = 1;
  return a;
}

Eigen::Vector3f srgb(float r, float g, float b) {
  return {srgb_to_linear(r / 255.f), srgb_to_linear(g / 255.f), srgb_to_linear(b / 255.f)};
}

}  // namespace

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
}

float linear_to_srgb8(float c) {
  constexpr int kSize = 4096;
  static const std::array<float, kSize + 1> table = [] {
    std::array<float, kSize + 1> t{};
    for (int i = 0; i <= kSize; ++i) t[i] = 255.0f * linear_to_srgb(static_cast<float>(i) / kSize);
    return t;
  }();
  const float f = std::clamp(c, 0.0f, 1.0f) * kSize;
  const int i = std::min(static_cast<int>(f), kSize - 1);
  return table[i] + (table[i + 1] - table[i]) * (f - static_cast<float>(i));
}

Material painted_material(Rng& rng) {
  Material m;
  static const Eigen::Vector3f palette[] = {srgb(235, 235, 230), srgb(200, 200, 205), srgb(60, 60, 65),
                                            srgb(150, 30, 35),   srgb(40, 70, 130),   srgb(220, 200, 160),
                                            srgb(90, 120, 90),   srgb(180, 180, 170), srgb(30, 30, 30)};
  m.albedo = palette[rng.integer(0, 8)].cwiseProduct(color_from(rng, 0.85f, 1.1f)).cwiseMin(1.0f);
  m.albedo2 = m.albedo * static_cast<float>(rng.uniform(0.8, 0.95));
  m.texture = rng.chance(0.5) ? Texture::kMottled : Texture::kPlain;
  m.scale = static_cast<float>(rng.uniform(4, 20));
  m.specular = static_cast<float>(rng.uniform(0.05, 0.35));
  m.shininess = static_cast<float>(rng.uniform(8, 64));
  m.seed = static_cast<uint32_t>(rng.next());
  return m;
}

Material metal_material(Rng& rng) {
  Material m;
  const float g = static_cast<float>(rng.uniform(0.35, 0.8));
  m.albedo = Eigen::Vector3f(g, g, g * static_cast<float>(rng.uniform(0.9, 1.05))).cwiseMin(1.0f);
  if (rng.chance(0.15)) m.albedo = srgb(200, 170, 90);  // brass
  m.albedo2 = m.albedo * 0.75f;
  m.texture = Texture::kBrushed;
  m.scale = static_cast<float>(rng.uniform(30, 80));
  m.specular = static_cast<float>(rng.uniform(0.4, 0.9));
  m.shininess = static_cast<float>(rng.uniform(32, 128));
  m.axis = random_axis(rng);
  m.seed = static_cast<uint32_t>(rng.next());
  return m;
}

Material plastic_material(Rng& rng, bool dark) {
  Material m;
  m.albedo = dark ? color_from(rng, 0.01f, 0.08f) : color_from(rng, 0.05f, 0.85f);
  m.albedo2 = m.albedo * 0.85f;
  m.texture = rng.chance(0.3) ? Texture::kSpeckle : Texture::kPlain;
  m.scale = static_cast<float>(rng.uniform(40, 120));
  m.specular = static_cast<float>(rng.uniform(0.1, 0.5));
  m.shininess = static_cast<float>(rng.uniform(16, 96));
  m.seed = static_cast<uint32_t>(rng.next());
  return m;
}

Material wood_material(Rng& rng) {
  Material m;
  static const Eigen::Vector3f woods[] = {srgb(160, 110, 65), srgb(120, 80, 45), srgb(200, 160, 110),
                                          srgb(90, 55, 35), srgb(215, 185, 140)};
  m.albedo = woods[rng.integer(0, 4)];
  m.albedo2 = m.albedo * static_cast<float>(rng.uniform(0.55, 0.8));
  m.texture = Texture::kWood;
  m.scale = static_cast<float>(rng.uniform(15, 40));
  m.specular = static_cast<float>(rng.uniform(0.02, 0.2));
  m.shininess = 12;
  m.axis = random_axis(rng);
  m.seed = static_cast<uint32_t>(rng.next());
  return m;
}

Material glass_material(Rng& rng) {
  Material m;
  m.albedo = color_from(rng, 0.01f, 0.05f);
  m.albedo2 = m.albedo;
  m.specular = static_cast<float>(rng.uniform(0.6, 1.0));
  m.shininess = static_cast<float>(rng.uniform(64, 200));
  m.seed = static_cast<uint32_t>(rng.next());
  return m;
}

Material rubber_material(Rng& rng) {
  Material m = plastic_material(rng, true);
  m.specular = 0.03f;
  m.texture = Texture::kStripes;
  m.scale = static_cast<float>(rng.uniform(10, 30));
  return m;
}

Lighting random_lighting(Rng& rng) {
  Lighting L;
  const float a = static_cast<float>(rng.uniform(0.12, 0.35));
  L.ambient = Eigen::Vector3f(a, a, a).cwiseProduct(color_from(rng, 0.9f, 1.1f));
  const int n = rng.integer(1, 3);
  for (int i = 0; i < n; ++i) {
    const double az = rng.uniform(0, 2 * std::numbers::pi), pol = rng.uniform(0.2, 1.2);
    const double r = rng.uniform(3, 7);
    Light l;
    l.position = Eigen::Vector3f(static_cast<float>(r * std::sin(pol) * std::cos(az)),
                                 static_cast<float>(r * std::sin(pol) * std::sin(az)),
                                 static_cast<float>(r * std::cos(pol)));
    const float power = static_cast<float>(rng.uniform(0.5, 1.1) / n * 1.6);
    l.color = color_from(rng, 0.85f, 1.1f) * power;
    L.lights.push_back(l);
  }
  return L;
}

Eigen::Vector3f shade(const Material& m, const Eigen::Vector3f& tc, const Eigen::Vector3f& normal,
                      const Eigen::Vector3f& p, const Lighting& L) {
  float t = 0;
  const Eigen::Vector3f q = tc * m.scale;
  switch (m.texture) {
    case Texture::kPlain:
      break;
    case Texture::kMottled:
      t = fbm(q, m.seed, 3);
      break;
    case Texture::kSpeckle:
      t = value_noise(q, m.seed) > 0.8f ? 1.0f : 0.0f;
      break;
    case Texture::kWood: {
      // Rings around the grain axis, bent by low-frequency noise.
      const Eigen::Vector3f radial = q - m.axis * m.axis.dot(q);
      const float ring = radial.norm() + 2.0f * fbm(q * 0.25f, m.seed, 2);
      t = 0.5f + 0.5f * std::sin(ring * 2.0f * std::numbers::pi_v<float>);
      t = t * t;
      break;
    }
    case Texture::kBrushed: {
      const Eigen::Vector3f stretched = q - m.axis * (m.axis.dot(q) * 0.97f);
      t = value_noise(stretched, m.seed) * 0.6f;
      break;
    }
    case Texture::kStripes:
      t = std::fmod(std::abs(q.x() + q.y() + q.z()), 1.0f) > 0.5f ? 0.6f : 0.0f;
      break;
  }
  const Eigen::Vector3f albedo = m.albedo + (m.albedo2 - m.albedo) * t;
  Eigen::Vector3f n = normal.normalized();
  const Eigen::Vector3f view = -p.normalized();
  if (n.dot(view) < 0) n = -n;  // inner faces of open parts are lit from the viewer's side
  Eigen::Vector3f c = albedo.cwiseProduct(L.ambient);
  for (const auto& l : L.lights) {
    Eigen::Vector3f to = l.position - p;
    const float d2 = std::max(to.squaredNorm(), 0.25f);
    to.normalize();
    const float lambert = std::max(0.0f, n.dot(to));
    if (lambert <= 0) continue;
    const float atten = 20.0f / d2;
    const Eigen::Vector3f h = (to + view).normalized();
    const float spec = m.specular * std::pow(std::max(0.0f, n.dot(h)), m.shininess);
    c += l.color.cwiseProduct(albedo * lambert + Eigen::Vector3f::Constant(spec)) * atten;
  }
  return c;
}

void paint_background(cv::Mat& img, Rng& rng) {
  const int kind = rng.integer(0, 3);
  const Eigen::Vector3f flat = srgb(216, 206, 189);
  const Eigen::Vector3f c1 = color_from(rng, 0.05f, 0.7f), c2 = color_from(rng, 0.05f, 0.7f);
  const float scale = static_cast<float>(rng.uniform(3, 25)) / static_cast<float>(img.cols);
  const float horizon = static_cast<float>(rng.uniform(0.35, 0.8)) * static_cast<float>(img.rows);
  const uint32_t seed = static_cast<uint32_t>(rng.next());
  for (int y = 0; y < img.rows; ++y) {
    auto* row = img.ptr<cv::Vec3f>(y);
    for (int x = 0; x < img.cols; ++x) {
      Eigen::Vector3f c;
      switch (kind) {
        case 0:
          c = flat;
          break;
        case 1:
          c = c1 + (c2 - c1) * (static_cast<float>(y) / static_cast<float>(img.rows));
          break;
        case 2: {
          const float n = fbm(Eigen::Vector3f(static_cast<float>(x) * scale, static_cast<float>(y) * scale, 0.5f), seed, 3);
          c = c1 + (c2 - c1) * n;
          break;
        }
        default: {
          const bool floor = static_cast<float>(y) > horizon;
          const float n = fbm(Eigen::Vector3f(static_cast<float>(x) * scale, static_cast<float>(y) * scale * (floor ? 3.0f : 1.0f), floor ? 7.5f : 0.5f), seed, 2);
          c = (floor ? c2 : c1) * (0.8f + 0.4f * n);
          break;
        }
      }
      row[x] = cv::Vec3f(c.x(), c.y(), c.z());
    }
  }
}

}  // namespace dfgap::synth
