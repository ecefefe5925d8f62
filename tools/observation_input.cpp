#include "tools/observation_input.h"

#include "ir/error.h"
#include "runtime/default_vocabulary.h"

namespace tools {

void add_observation_options(CLI::App* cmd, ObservationArgs& args) {
  cmd->add_option("--obs", args.obs_file, "observation file (JSON, docs/observation.md)");
  cmd->add_flag("--synthetic", args.synthetic, "use a synthetic observation made from --seed");
  cmd->add_option("--seed", args.seed, "seed of the synthetic observation (default 0)");
  cmd->add_option("--vocab", args.vocab,
                  "WordPiece vocab.txt of the checkpoint (default: the built-in vocabulary)");
}

runtime::ObservationSpec observation_spec(const frontend::ModelConfig& config) {
  runtime::ObservationSpec spec;
  spec.views = config.sve ? config.sve->views : 1;
  spec.image_size = config.sve ? config.sve->image_size : 224;
  spec.state_dim = config.state_dim;
  return spec;
}

runtime::Observation load_observation_for(const ObservationArgs& args,
                                          const frontend::ModelConfig& config) {
  if (args.synthetic == !args.obs_file.empty())
    throw ir::Error("give exactly one of --obs FILE and --synthetic [--seed S]");
  const runtime::ObservationSpec spec = observation_spec(config);
  return args.synthetic ? runtime::synthetic_observation(spec, args.seed)
                        : runtime::load_observation(args.obs_file, spec);
}

ir::Inputs bind_for(const runtime::Observation& obs, const ObservationArgs& args,
                    const frontend::ModelConfig& config) {
  const runtime::WordPiece vocabulary = runtime::load_vocabulary(args.vocab);
  return runtime::bind_observation(obs, vocabulary, observation_spec(config), config.text_tokens);
}

}  // namespace tools
