#include "tests/tiny_model.h"

#include <utility>
#include <vector>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/param_source.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/frontend/vla_builder.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/quantize.h"
#include "input/default_vocabulary.h"
#include "input/observation.h"

namespace tiny_model {
namespace {

ir::Graph make_tiny_fixed_graph() {
  const frontend::ModelConfig config = frontend::load_model_config("tiny");
  const frontend::SyntheticCheckpoint synthetic =
      frontend::make_synthetic_checkpoint(config, 3, 1, frontend::SieForm::training);
  const frontend::Checkpoint checkpoint =
        frontend::in_memory_checkpoint("synthetic tiny", synthetic.tensors, synthetic.metadata);
  frontend::CheckpointParams params(checkpoint);
  ir::Graph model = frontend::build_model(config, params);
  const std::vector<ir::Inputs> observations = frontend::calibration_inputs_for(model, 7, 2);
  const ir::Graph inference = passes::run_pipeline(std::move(model), observations, nullptr);
  std::vector<ir::Inputs> calibration = frontend::calibration_inputs(config, 11, 2);
  for (ir::Inputs& in : calibration) in = ir::select_inputs(inference, std::move(in));
  return passes::quantize(inference, {}, calibration);
}

}  // namespace

const ir::Graph& tiny_fixed_graph() {
  static const ir::Graph graph = make_tiny_fixed_graph();
  return graph;
}

const ir::Inputs& tiny_observation() {
  static const ir::Inputs inputs = [] {
    const frontend::ModelConfig config = frontend::load_model_config("tiny");
    input::ObservationSpec spec;
    spec.views = config.sve->views;
    spec.image_size = config.sve->image_size;
    spec.state_dim = config.state_dim;
    const input::Observation obs = input::synthetic_observation(spec, 29);
    return ir::select_inputs(tiny_fixed_graph(),
                             input::bind_observation(obs, input::default_vocabulary(), spec,
                                                     config.text_tokens));
  }();
  return inputs;
}

}  // namespace tiny_model
