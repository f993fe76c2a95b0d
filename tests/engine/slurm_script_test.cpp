// The sbatch array script, as text: what a cluster receives for a sweep, checked without one
// (the end-to-end run on a real one-node cluster is tests/cluster/).
#include "iif/slurm_script.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace iif {
namespace {

TEST(SlurmArraySpec, RangesSortedWithoutDuplicatesAndAThrottle) {
  EXPECT_EQ(slurm_array_spec({0, 1, 2, 3}), "0-3");
  EXPECT_EQ(slurm_array_spec({0, 1, 2, 3}, 2), "0-3%2");
  EXPECT_EQ(slurm_array_spec({7, 3, 0, 5, 8, 9, 3}), "0,3,5,7-9");
  EXPECT_EQ(slurm_array_spec({4}), "4");
  EXPECT_THROW(slurm_array_spec({}), std::invalid_argument);
}

TEST(ShellQuote, SafeWordsBareOthersSingleQuoted) {
  EXPECT_EQ(shell_quote("/a/b-c_d.json"), "/a/b-c_d.json");
  EXPECT_EQ(shell_quote("x=1,2"), "x=1,2");
  EXPECT_EQ(shell_quote("a b"), "'a b'");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_EQ(shell_quote("$HOME"), "'$HOME'");
  EXPECT_EQ(shell_quote(""), "''");
}

SlurmArrayJob sweep_job() {
  SlurmArrayJob j;
  j.job_name = "iif-sweep-tiny";
  j.tasks = {0, 2, 3};
  j.log_dir = "/shared/out/logs";
  j.workdir = "/shared/out";
  j.command = {"/opt/iif/bin/iif", "sweep", "/shared/s.json", "--variant", "{task}", "--out", "/shared/out/tasks/{task}",
               "--set", "scene=/data/my scene"};
  return j;
}

TEST(SbatchArrayScript, OneTaskPerIndexWithLogsAndTheTaskIndexInTheCommand) {
  std::string s = sbatch_array_script(sweep_job());
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  EXPECT_NE(s.find("#SBATCH --job-name=iif-sweep-tiny\n"), std::string::npos);
  EXPECT_NE(s.find("#SBATCH --array=0,2-3\n"), std::string::npos) << s;
  EXPECT_NE(s.find("#SBATCH --output=/shared/out/logs/%a-%A.out\n"), std::string::npos) << s;
  EXPECT_NE(s.find("#SBATCH --chdir=/shared/out\n"), std::string::npos);
  // No resource lines unless asked: the cluster's defaults apply.
  EXPECT_EQ(s.find("--partition"), std::string::npos);
  EXPECT_EQ(s.find("--time"), std::string::npos);
  EXPECT_EQ(s.find("--mem"), std::string::npos);
  EXPECT_EQ(s.find("--cpus-per-task"), std::string::npos);
  // exec, so that scancel's SIGTERM reaches iif rather than a waiting shell.
  EXPECT_NE(s.find("\nexec /opt/iif/bin/iif sweep /shared/s.json --variant \"$SLURM_ARRAY_TASK_ID\" --out "
                   "/shared/out/tasks/\"$SLURM_ARRAY_TASK_ID\" --set 'scene=/data/my scene'\n"),
            std::string::npos)
      << s;
}

TEST(SbatchArrayScript, ResourcesThrottleAndExtraLines) {
  SlurmArrayJob j = sweep_job();
  j.partition = "gpu";
  j.time = "2:00:00";
  j.mem = "16G";
  j.cpus = 8;
  j.max_parallel = 2;
  j.sbatch_args = {"--account=vision", "--qos=low"};
  std::string s = sbatch_array_script(j);
  for (const char* line : {"#SBATCH --array=0,2-3%2\n", "#SBATCH --partition=gpu\n", "#SBATCH --time=2:00:00\n",
                           "#SBATCH --mem=16G\n", "#SBATCH --cpus-per-task=8\n", "#SBATCH --account=vision\n",
                           "#SBATCH --qos=low\n"})
    EXPECT_NE(s.find(line), std::string::npos) << line << " in\n" << s;
  // Every #SBATCH line comes before the first command: sbatch stops reading them there.
  EXPECT_LT(s.rfind("#SBATCH"), s.find("set -eu"));
}

TEST(SbatchArrayScript, RefusesWhatSbatchCannotRead) {
  SlurmArrayJob j = sweep_job();
  j.log_dir = "/shared/my out/logs";
  EXPECT_THROW(sbatch_array_script(j), std::invalid_argument);
  j = sweep_job();
  j.sbatch_args = {"--comment=two words"};
  EXPECT_THROW(sbatch_array_script(j), std::invalid_argument);
  j = sweep_job();
  j.command.clear();
  EXPECT_THROW(sbatch_array_script(j), std::invalid_argument);
  j = sweep_job();
  j.tasks.clear();
  EXPECT_THROW(sbatch_array_script(j), std::invalid_argument);
}

}  // namespace
}  // namespace iif
