#include "compiler/frontend/fusion_builder.h"

#include <string>

namespace frontend {

using ir::ValueId;

ValueId linear_bn(GraphBuilder& b, const ModelConfig& c, ValueId x, const std::string& key,
                  int64_t in, int64_t out, const std::string& name) {
  const ValueId y = b.linear(x, key + ".linear", in, out, true, name + ".linear");
  return b.batchnorm(y, key + ".bn", out, -1, c.bn_eps, name);
}

ValueId spiking_projection(GraphBuilder& b, const ModelConfig& c, ValueId spikes,
                           const std::string& key, const std::string& name) {
  const ValueId y = linear_bn(b, c, spikes, key, c.d, c.d, name);
  return b.lif(y, c.neuron, name + ".sn");
}

namespace {

// One MWSF layer; returns the memory M [N_v + N_l, d].
ValueId mwsf_layer(GraphBuilder& b, const ModelConfig& c, int64_t i, ValueId z_v, ValueId z_l,
                   ValueId mask) {
  const std::string p = "mwsf." + std::to_string(i);
  // Eq. (fusion_projection): each projection has its own SN of its input in training form;
  // cse merges the identical neuron populations.
  const ValueId q_v = spiking_projection(b, c, b.lif(z_v, c.neuron, p + ".q_v.in_sn"),
                                         p + ".q_v", p + ".q_v");
  const ValueId v_v = spiking_projection(b, c, b.lif(z_v, c.neuron, p + ".v_v.in_sn"),
                                         p + ".v_v", p + ".v_v");
  const ValueId k_l = spiking_projection(b, c, b.lif(z_l, c.neuron, p + ".k_l.in_sn"),
                                         p + ".k_l", p + ".k_l");
  const ValueId v_l = spiking_projection(b, c, b.lif(z_l, c.neuron, p + ".v_l.in_sn"),
                                         p + ".v_l", p + ".v_l");
  // R = Q_v K_l^T, integer counts [1, N_v, N_l].
  const ValueId r = b.qk_matmul(q_v, k_l, 1, p + ".r");
  // Eq. (wta_selection) and Eq. (visual_context): visual rows pick up to k_v valid text keys.
  const ValueId wta_v = b.wta_topk(r, mask, c.k_v, p + ".wta_v");
  const ValueId a_v = b.sv_matmul(wta_v, v_l, 1, 1.0, p + ".ctx_v.routed");
  const ValueId ctx_v = linear_bn(b, c, b.lif(a_v, c.neuron, p + ".ctx_v.sn"), p + ".ctx_v",
                                  c.d, c.d, p + ".ctx_v");
  const ValueId c_v = b.add(z_v, ctx_v, p + ".c_v");
  // Eq. (bidirectional_wta): text rows pick up to k_l visual keys from R^T.
  const ValueId r_t = b.transpose(r, {0, 2, 1}, p + ".r_t");
  const ValueId wta_l = b.wta_topk(r_t, std::nullopt, c.k_l, p + ".wta_l");
  const ValueId a_l = b.sv_matmul(wta_l, v_v, 1, 1.0, p + ".ctx_l.routed");
  const ValueId ctx_l = linear_bn(b, c, b.lif(a_l, c.neuron, p + ".ctx_l.sn"), p + ".ctx_l",
                                  c.d, c.d, p + ".ctx_l");
  const ValueId c_l = b.add(z_l, ctx_l, p + ".c_l");
  // Eq. (fused_memory): M = [C_v; C_l] + gamma * BN(Linear(SN([C_v; C_l]))).
  const ValueId cat = b.concat({c_v, c_l}, 0, p + ".cat");
  const ValueId upd = linear_bn(b, c, b.lif(cat, c.neuron, p + ".mem.sn"), p + ".mem", c.d, c.d,
                                p + ".mem");
  const ValueId scaled = b.channel_scale(upd, p + ".gamma", c.d, ParamRole::gamma, p + ".gamma");
  return b.add(cat, scaled, p + ".m");
}

}  // namespace

ValueId build_fusion_and_action(GraphBuilder& b, const ModelConfig& c, const FusionInputs& in) {
  b.set_module("mwsf");
  ValueId z_v = in.z_v, z_l = in.z_l;
  const int64_t n_v = b.shape(z_v)[0], n_l = b.shape(z_l)[0], n_s = b.shape(in.z_s)[0];
  // Without MWSF layers the memory is [Z_v; Z_l] itself; each layer builds its own from Z_v, Z_l.
  ValueId memory = c.mwsf_layers == 0 ? b.concat({z_v, z_l}, 0, "mwsf.input") : -1;
  for (int64_t i = 0; i < c.mwsf_layers; ++i) {
    memory = mwsf_layer(b, c, i, z_v, z_l, in.attention_mask);
    if (i + 1 < c.mwsf_layers) {
      z_v = b.slice(memory, 0, 0, n_v, "mwsf." + std::to_string(i) + ".z_v_next");
      z_l = b.slice(memory, 0, n_v, n_l, "mwsf." + std::to_string(i) + ".z_l_next");
    }
  }

  b.set_module("spike_act");
  const std::string p = "spike_act";
  // Q_a = SN(BN(Linear(SN(P_a)))): input independent, folded to a constant at compile time.
  const ValueId p_a = b.constant(p + ".action_tokens", {c.chunk, c.d}, ParamRole::action_tokens,
                                 p + ".action_tokens");
  const ValueId q_a = spiking_projection(b, c, b.lif(p_a, c.neuron, p + ".q.in_sn"), p + ".q",
                                         p + ".q");
  // M~ = [M; Z_s], N_m = N_v + N_l + N_s.
  const ValueId m_tilde = b.concat({memory, in.z_s}, 0, p + ".memory");
  const ValueId k = spiking_projection(b, c, b.lif(m_tilde, c.neuron, p + ".k.in_sn"), p + ".k",
                                       p + ".k");
  const ValueId v = spiking_projection(b, c, b.lif(m_tilde, c.neuron, p + ".v.in_sn"), p + ".v",
                                       p + ".v");
  // Valid keys: every visual and state token, the real text tokens.
  const ValueId ones_v = b.literal(p + ".valid_visual", ir::make_tensor({n_v}, 1.0),
                                   ir::Domain::real);
  const ValueId ones_s = b.literal(p + ".valid_state", ir::make_tensor({n_s}, 1.0),
                                   ir::Domain::real);
  const ValueId valid = b.concat({ones_v, in.attention_mask, ones_s}, 0, p + ".valid_keys");
  const ValueId r_a = b.qk_matmul(q_a, k, 1, p + ".r");
  const ValueId wta = b.wta_topk(r_a, valid, c.k_a, p + ".wta");
  const ValueId routed = b.sv_matmul(wta, v, 1, 1.0, p + ".routed");
  // Eq. (spkact): A = tanh(Avg_T(Linear_a(SN(WTA_k(R_a) V)))).
  const ValueId out = b.linear(b.lif(routed, c.neuron, p + ".out.sn"), p + ".out", c.d,
                               c.action_dim, true, p + ".out");
  return b.tanh(b.mean_t(out, p + ".mean_t"), "actions");
}

}  // namespace frontend
