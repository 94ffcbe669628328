// `graspd study slurm`: an sbatch job array (one shard per task) and a collect step after it;
// and the `graspd study` command line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "engine/study/study.hpp"
#include "server/study.hpp"

namespace graspd::server {
namespace {

namespace fs = std::filesystem;

/// Single-quotes `s` for a POSIX shell.
std::string sh(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void write_script(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  out << text;
  out.close();
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
}

std::string header(const std::string& job, const StudySlurmOptions& o, const fs::path& logs) {
  std::string h = "#!/bin/bash\n";
  h += "#SBATCH --job-name=" + job + "\n";
  h += "#SBATCH --output=" + (logs / (job + "-%A_%a.out")).string() + "\n";
  h += "#SBATCH --time=" + o.time_limit + "\n";
  if (!o.partition.empty()) h += "#SBATCH --partition=" + o.partition + "\n";
  return h;
}

}  // namespace

int study_slurm(const StudySlurmOptions& o) {
  if (o.tasks < 1 || o.tasks > 100000) throw std::runtime_error("--tasks must be in [1, 100000]");
  if (o.cpus_per_task < 1 || o.cpus_per_task > 256) throw std::runtime_error("--cpus-per-task must be in [1, 256]");
  const engine::study::Study study = engine::study::load_study_file(o.file);  // a bad file fails here, not on the cluster
  const std::size_t runs = engine::study::expand(study).size();
  const fs::path out = fs::absolute(o.out_dir.empty() ? fs::path("study-results") / study.name : fs::path(o.out_dir));
  const fs::path scripts = o.script_dir.empty() ? out : fs::absolute(o.script_dir);
  const fs::path logs = out / "slurm-logs";
  fs::create_directories(logs);
  fs::create_directories(scripts);
  const std::string exe = o.graspd_binary.empty() ? fs::read_symlink("/proc/self/exe").string() : fs::absolute(o.graspd_binary).string();
  const std::string file = fs::absolute(o.file).string();
  const std::string n = std::to_string(o.tasks);

  std::string array = header("graspd-" + study.name, o, logs);
  array += "#SBATCH --array=0-" + std::to_string(o.tasks - 1) + "\n";
  array += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  array += "# " + std::to_string(runs) + " runs of " + study.name + " in " + n + " shards; a task that is requeued or\n"
           "# resubmitted skips the runs its shard has done (one result file per run in " + (out / "runs").string() + ").\n";
  array += "set -euo pipefail\n";
  array += "exec " + sh(exe) + " study run " + sh(file) + " --out " + sh(out.string()) + " --shard \"${SLURM_ARRAY_TASK_ID}/" + n +
           "\" --jobs \"${SLURM_CPUS_PER_TASK:-" + std::to_string(o.cpus_per_task) + "}\"\n";
  write_script(scripts / "study.sbatch", array);

  std::string collect = header("graspd-" + study.name + "-collect", o, logs);
  collect += "#SBATCH --cpus-per-task=1\nset -euo pipefail\n";
  collect += "exec " + sh(exe) + " study collect " + sh(out.string()) + "\n";
  write_script(scripts / "collect.sbatch", collect);

  std::string submit = "#!/bin/bash\n# Submits the study's job array, then its collect step once every task has succeeded.\n";
  submit += "set -euo pipefail\n";
  submit += "array=$(sbatch --parsable " + sh((scripts / "study.sbatch").string()) + ")\n";
  submit += "array=${array%%;*}\n";
  submit += "collect=$(sbatch --parsable --dependency=afterok:${array} " + sh((scripts / "collect.sbatch").string()) + ")\n";
  submit += "collect=${collect%%;*}\n";
  submit += "echo \"array ${array} collect ${collect}\"\n";
  write_script(scripts / "submit.sh", submit);
  std::printf("%s: %zu runs in %d array tasks\nsubmit with: %s\n", study.name.c_str(), runs, o.tasks,
              (scripts / "submit.sh").string().c_str());
  return 0;
}

void add_study_commands(CLI::App& app, StudyCommands& c) {
  c.study = app.add_subcommand("study", "run a study file (a grid of runs) here or on a cluster, merge and report it");
  c.study->require_subcommand(1);
  c.run_cmd = c.study->add_subcommand("run", "run the study's runs that have no result yet (resumable)");
  c.run_cmd->add_option("file", c.run.file, "the study file (YAML or JSON)")->required()->check(CLI::ExistingFile);
  c.run_cmd->add_option("--out", c.run.out_dir, "results folder (default: study-results/<name>)");
  c.run_cmd->add_option("--jobs,-j", c.run.jobs, "runs at once")->capture_default_str()->check(CLI::Range(1, 256));
  c.run_cmd->add_option("--shard", c.run.shard, "run only shard i of N (i/N, 0 <= i < N): every N-th run from the i-th");
  c.run_cmd->add_flag("--retry-failed", c.run.retry_failed, "rerun the runs whose result is an error, crash or timeout");
  c.run_cmd->add_option("--timeout", c.run.timeout_s, "wall seconds after which a run is killed (default: the study's timeout_s)");
  c.run_cmd->add_option("--graspd", c.run.graspd_binary, "the graspd binary the runs use (default: this one)");

  c.collect_cmd = c.study->add_subcommand("collect", "merge the results of several folders (shards) into one table");
  c.collect_cmd->add_option("dirs", c.collect_dirs, "results folders")->required();
  c.collect_cmd->add_option("--out", c.collect_out, "merged results folder (default: the first folder)");

  c.slurm_cmd = c.study->add_subcommand("slurm", "write an sbatch job array for the study, and its collect step");
  c.slurm_cmd->add_option("file", c.slurm.file, "the study file")->required()->check(CLI::ExistingFile);
  c.slurm_cmd->add_option("--tasks", c.slurm.tasks, "array tasks (shards)")->capture_default_str();
  c.slurm_cmd->add_option("--cpus-per-task", c.slurm.cpus_per_task, "CPUs (runs at once) per task")->capture_default_str();
  c.slurm_cmd->add_option("--out", c.slurm.out_dir, "results folder on the shared file system (default: study-results/<name>)");
  c.slurm_cmd->add_option("--scripts", c.slurm.script_dir, "where the scripts go (default: the results folder)");
  c.slurm_cmd->add_option("--partition", c.slurm.partition, "sbatch --partition");
  c.slurm_cmd->add_option("--time", c.slurm.time_limit, "sbatch --time of each task")->capture_default_str();
  c.slurm_cmd->add_option("--graspd", c.slurm.graspd_binary, "the graspd binary on the nodes (default: this one)");

  c.report_cmd = c.study->add_subcommand("report", "write DIR/report/: a self-contained HTML report and SVG/PNG figures");
  c.report_cmd->add_option("dir", c.report_dir, "results folder")->required()->check(CLI::ExistingDirectory);
}

int dispatch_study(const StudyCommands& c) {
  if (c.study == nullptr || !c.study->parsed()) return -1;
  if (c.run_cmd->parsed()) return study_run(c.run);
  if (c.collect_cmd->parsed()) return study_collect(c.collect_dirs, c.collect_out);
  if (c.slurm_cmd->parsed()) return study_slurm(c.slurm);
  if (c.report_cmd->parsed()) return study_report(c.report_dir);
  return -1;
}

}  // namespace graspd::server
