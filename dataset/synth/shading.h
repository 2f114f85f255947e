#pragma once
// Materials with procedural solid textures, point lights and backgrounds. Colours are linear RGB
// in [0, 1]; the view is converted to sRGB once at the end.
#include <cstdint>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "dataset/synth/rng.h"

namespace dfgap::synth {

enum class Texture { kPlain, kMottled, kWood, kBrushed, kSpeckle, kStripes };

struct Material {
  Eigen::Vector3f albedo{0.5f, 0.5f, 0.5f};
  Eigen::Vector3f albedo2{0.4f, 0.4f, 0.4f};  // second colour the texture blends towards
  Texture texture = Texture::kPlain;
  float scale = 8.0f;     // texture features per metre
  float specular = 0.1f;  // Blinn-Phong weight
  float shininess = 16.0f;
  Eigen::Vector3f axis{0, 0, 1};  // grain / brush direction
  uint32_t seed = 0;
};

struct Light {
  Eigen::Vector3f position;  // camera frame once prepared for a view
  Eigen::Vector3f color;
};

struct Lighting {
  Eigen::Vector3f ambient{0.2f, 0.2f, 0.2f};
  std::vector<Light> lights;
};

// Random but plausible materials for the kinds of surface the objects have.
Material painted_material(Rng& rng);
Material metal_material(Rng& rng);
Material plastic_material(Rng& rng, bool dark = false);
Material wood_material(Rng& rng);
Material glass_material(Rng& rng);
Material rubber_material(Rng& rng);

// Lights on the upper hemisphere around the object, in world coordinates.
Lighting random_lighting(Rng& rng);

Eigen::Vector3f shade(const Material& m, const Eigen::Vector3f& tex_coord, const Eigen::Vector3f& normal,
                      const Eigen::Vector3f& p_cam, const Lighting& cam_lighting);

// Fills a linear-RGB CV_32FC3 image with a background: GAPartNet's flat (216, 206, 189), a
// gradient, a textured wall or a wall-and-floor split.
void paint_background(cv::Mat& linear_rgb, Rng& rng);

float srgb_to_linear(float c);
float linear_to_srgb(float c);
// linear_to_srgb scaled to [0, 255], through a table (it runs for every pixel of every view).
float linear_to_srgb8(float c);

}  // namespace dfgap::synth
