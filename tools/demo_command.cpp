// `neurotile demo [--out DIR] [--model M] [--seed S]`: the whole job on the embedded default, one
// step after another, each printed as the command a user would type: a synthetic checkpoint of
// the libero model, its inventory, and the float reference on a synthetic observation.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "ir/error.h"
#include "tools/command.h"
#include "tools/report.h"

namespace tools {
namespace {

struct DemoArgs {
  std::string out = "demo-out";
  std::string model = "libero";
  uint64_t seed = 0;
};

std::string self_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw ir::Error("cannot find the neurotile executable (/proc/self/exe)");
  return p.string();
}

// Runs this executable with `args`, as a child process; throws when it fails.
void run_step(const std::vector<std::string>& args) {
  std::string shown = "neurotile";
  for (const std::string& a : args) shown += " " + a;
  fmt::print("\n$ {}\n", shown);
  std::fflush(stdout);
  const std::string exe = self_path();
  std::vector<char*> argv{const_cast<char*>(exe.c_str())};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw ir::Error("cannot start a process for: " + shown);
  if (pid == 0) {
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw ir::Error("demo step failed: " + shown);
}

void run_demo(const DemoArgs& a) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  fs::create_directories(a.out);
  const std::string ckpt = (fs::path(a.out) / (a.model + ".safetensors")).string();
  const std::string seed = std::to_string(a.seed);
  auto json = [&](const std::string& name) { return (fs::path(a.out) / name).string(); };
  run_step({"init-checkpoint", "--model", a.model, "--seed", seed, "-o", ckpt, "--json",
            json("init-checkpoint.json")});
  run_step({"inspect", ckpt, "--json", json("inspect.json")});
  run_step({"eval", ckpt, "--synthetic", "--seed", seed, "--json", json("eval.json")});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::ifstream in(json("inspect.json"));
  const nlohmann::json inspect = nlohmann::json::parse(in);
  fmt::print("\ndemo summary ({}, seed {}): {} parameters, {} dense MACs per forward; "
             "checkpoint, JSON reports in {}/; {:.1f} s\n",
             a.model, a.seed, si(inspect["params"]["total"].get<double>()),
             si(inspect["macs"]["total"].get<double>()), a.out, seconds);
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Run the whole job on the embedded default (a synthetic libero checkpoint)");
  cmd->add_option("--out", args->out, "output folder (default demo-out)");
  cmd->add_option("--model", args->model, "model config (default libero)");
  cmd->add_option("--seed", args->seed, "seed of the checkpoint and the observation (default 0)");
  cmd->callback([args] { run_demo(*args); });
}

}  // namespace tools
