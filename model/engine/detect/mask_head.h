#pragma once
// The parts of the Mask R-CNN mask predictor outside the dense kernels (torchvision's
// MaskRCNNPredictor and maskrcnn_inference): the 2x2 stride-2 transposed convolution
// conv5_mask with its ReLU, and the label's mask probabilities from the 1x1 conv's logits.
namespace dfgap::engine::detect {

// PyTorch's ConvTranspose2d weight (Cin, Cout, 2, 2) to the engine's OHWI (Cout, 2, 2, Cin);
// the model-file loader's conversion for this layer (seg.roi_heads.mask_predictor.conv5_mask).
void deconv_weight_from_torch(const float* torch_weight, int cin, int cout, float* ohwi);

// ConvTranspose2d(cin, cout, kernel 2, stride 2, padding 0) then ReLU: in (h, w, cin) NHWC,
// weight OHWI (cout, 2, 2, cin), bias (cout), out (2h, 2w, cout). Each output pixel has exactly
// one input pixel: out[2y + ky, 2x + kx, o] = relu(bias[o] + sum_i in[y, x, i] w[o, ky, kx, i]).
void deconv2x2_relu(const float* in, int h, int w, int cin, const float* weight, const float* bias,
                    int cout, float* out);

// maskrcnn_inference for one detection: sigmoid of channel `label` of logits (m, m, classes)
// NHWC into probs (m, m), the input paste_mask takes.
void mask_probabilities(const float* logits, int m, int classes, int label, float* probs);

}  // namespace dfgap::engine::detect
