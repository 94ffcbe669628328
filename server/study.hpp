// `graspd study`: runs a study file's runs as child processes of `graspd run` (here, or one shard
// of them on a cluster), merges shard results, writes Slurm scripts and the report.
#pragma once

#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace graspd::server {

struct StudyRunOptions {
  std::string file;             ///< the study file (YAML or JSON)
  std::string out_dir;          ///< "" : study-results/<name>
  std::string shard;            ///< "" or "i/N"
  int jobs = 1;                 ///< runs at once
  bool retry_failed = false;    ///< rerun runs whose result is an error, crash or timeout
  double timeout_s = 0;         ///< > 0 : overrides the study's timeout_s
  std::string graspd_binary;    ///< "" : this executable
};

/// Runs the study's runs that have no result yet in out_dir/runs (each in its own process, at
/// most `jobs` at once, each killed after the timeout), shows progress on stderr, then writes
/// out_dir/results.csv, summary.json and summary.csv from every result in out_dir. Returns 0,
/// 1 when some run failed, 130 when interrupted (SIGINT/SIGTERM: finished runs stay done).
int study_run(const StudyRunOptions& options);

/// Merges the runs/ of `dirs` into out_dir (results, summary, the study file). Returns 0.
int study_collect(const std::vector<std::string>& dirs, const std::string& out_dir);

struct StudySlurmOptions {
  std::string file, out_dir, script_dir;  ///< script_dir "" : out_dir
  int tasks = 4;                 ///< array tasks (= shards)
  int cpus_per_task = 1;         ///< --jobs of each shard
  std::string partition, time_limit = "24:00:00", graspd_binary;
};
/// Writes study.sbatch (the array, one shard per task), collect.sbatch and submit.sh (submits
/// the array, then the collect step with --dependency=afterok on it). Returns 0.
int study_slurm(const StudySlurmOptions& options);

/// Writes out_dir/report/ : report.html (self-contained), the figures as SVG and (with
/// rsvg-convert on PATH) PNG. Returns 0.
int study_report(const std::string& dir);

/// Adds `study` with its subcommands run, collect, slurm and report to `app`; `dispatch` then
/// runs the one that was parsed (returns -1 when none was).
struct StudyCommands {
  StudyRunOptions run;
  StudySlurmOptions slurm;
  std::vector<std::string> collect_dirs;
  std::string collect_out, report_dir;
  CLI::App *study = nullptr, *run_cmd = nullptr, *collect_cmd = nullptr, *slurm_cmd = nullptr, *report_cmd = nullptr;
};
void add_study_commands(CLI::App& app, StudyCommands& commands);
int dispatch_study(const StudyCommands& commands);

}  // namespace graspd::server
