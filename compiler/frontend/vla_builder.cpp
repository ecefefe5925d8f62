#include "compiler/frontend/vla_builder.h"

#include "compiler/frontend/fusion_builder.h"
#include "ir/error.h"

namespace frontend {

using ir::Domain;
using ir::ValueId;

SieForm detect_sie_form(const ModelConfig&, const ParamSource& params) {
  return params.has("sie.bert.encoder.layer.0.attention.H2") ? SieForm::training
                                                             : SieForm::fused;
}

namespace {

struct TextInputs {
  ValueId tokens, token_types, attention_mask;
};

TextInputs text_inputs(GraphBuilder& b, const ModelConfig& c) {
  return {b.input("tokens", {c.text_tokens}, Domain::token),
          b.input("token_types", {c.text_tokens}, Domain::token),
          b.input("attention_mask", {c.text_tokens}, Domain::real)};
}

ValueId image_input(GraphBuilder& b, const ModelConfig& c, const std::string& name) {
  const int64_t s = c.sve->image_size;
  return b.input(name, {c.sve->in_channels, s, s}, Domain::real);
}

// Puts the nodes of two identical, independent node ranges [a, b) and [b, e) in alternating
// order (still topological: neither range reads the other). Same-depth layers of the two SVE
// views are then next to each other, so calibration sees both views of a shared layer at once.
void interleave(ir::Graph& g, size_t a, size_t b, size_t e) {
  if (e - b != b - a) return;
  std::vector<ir::Node> nodes(g.nodes.begin(), g.nodes.begin() + static_cast<std::ptrdiff_t>(a));
  for (size_t i = 0; i < b - a; ++i) {
    nodes.push_back(std::move(g.nodes[a + i]));
    nodes.push_back(std::move(g.nodes[b + i]));
  }
  for (size_t i = e; i < g.nodes.size(); ++i) nodes.push_back(std::move(g.nodes[i]));
  g.nodes = std::move(nodes);
  for (size_t i = 0; i < g.nodes.size(); ++i)
    for (ValueId out : g.nodes[i].outputs) g.value(out).producer_node = static_cast<int32_t>(i);
}

void build_vla(GraphBuilder& b, ir::Graph& g, const ModelConfig& c, ParamSource& params) {
  std::vector<ValueId> views{image_input(b, c, "image_main")};
  if (c.sve->views == 2) views.push_back(image_input(b, c, "image_wrist"));
  const TextInputs text = text_inputs(b, c);
  const ValueId state = b.input("state", {c.state_dim}, Domain::real);

  // Eq. (sve_encoding): Z_v = BN(Linear_v([Z_main; Z_wrist])), static over T.
  std::vector<ValueId> features;
  const char* view_names[] = {"main", "wrist"};
  std::vector<size_t> starts;
  for (size_t i = 0; i < views.size(); ++i) {
    starts.push_back(g.nodes.size());
    features.push_back(build_sve_view(b, c, views[i], view_names[i]));
  }
  if (views.size() == 2) interleave(g, starts[0], starts[1], g.nodes.size());
  b.set_module("projections");
  const ValueId z_sve = features.size() == 1 ? features[0] : b.concat(features, 0, "sve.output");
  const ValueId z_v = linear_bn(b, c, z_sve, "vision_proj", c.sve->out_channels, c.d, "z_v");

  // Eq. (sie): Z_l = BN(Linear_l(Z_text)), timed.
  const ValueId z_text = build_sie(b, c, text.tokens, text.token_types, text.attention_mask,
                                   detect_sie_form(c, params));
  b.set_module("projections");
  const ValueId z_l = linear_bn(b, c, z_text, "text_proj", c.sie->hidden, c.d, "z_l");

  // State encoder: BN(Linear(d_s -> N_s d)) reshaped to N_s x d before BatchNorm1d(d).
  b.set_module("state_enc");
  const ValueId row = b.reshape(state, {1, c.state_dim}, "state_enc.row");
  const ValueId lin = b.linear(row, "state_enc.linear", c.state_dim, c.state_tokens * c.d, true,
                               "state_enc.linear");
  const ValueId tokens = b.reshape(lin, {c.state_tokens, c.d}, "state_enc.tokens");
  const ValueId z_s = b.batchnorm(tokens, "state_enc.bn", c.d, -1, c.bn_eps, "z_s");

  const ValueId actions =
      build_fusion_and_action(b, c, {z_v, z_l, z_s, text.attention_mask});
  g.outputs = {actions};
}

void build_sve_classifier(GraphBuilder& b, ir::Graph& g, const ModelConfig& c) {
  const ValueId image = image_input(b, c, "image_main");
  const ValueId tokens = build_sve_view(b, c, image, "main", "");
  // The public head: spatial mean of the residual stream, MultiSpike with Norm = 1, Linear.
  b.set_module("head");
  const ValueId pooled = b.mean_axis(tokens, 0, "head.pooled");
  const ValueId counts = b.multispike(pooled, c.sve->D, "head.spikes", 1.0);
  const ValueId logits = b.linear(counts, "head", c.sve->out_channels, c.classes, true, "logits");
  g.outputs = {logits};
}

void build_sie_encoder(GraphBuilder& b, ir::Graph& g, const ModelConfig& c, ParamSource& params) {
  const TextInputs text = text_inputs(b, c);
  g.outputs = {build_sie(b, c, text.tokens, text.token_types, text.attention_mask,
                         detect_sie_form(c, params))};
}

}  // namespace

ir::Graph build_model(const ModelConfig& config, ParamSource& params) {
  ir::Graph g;
  g.model = config.name;
  g.timesteps = config.T;
  GraphBuilder b(g, params);
  switch (config.kind) {
    case ModelConfig::Kind::vla: build_vla(b, g, config, params); break;
    case ModelConfig::Kind::sve_classifier: build_sve_classifier(b, g, config); break;
    case ModelConfig::Kind::sie_encoder: build_sie_encoder(b, g, config, params); break;
  }
  return g;
}

}  // namespace frontend
