// A real one-node Slurm from Debian's packages (slurm-wlm 22.05 with munge): the test's set-up
// takes slurmctld, slurmd, the client commands, the plugins and munge out of the packages
// (apt-get download, dpkg-deb -x: nothing is installed, no service starts) into the build tree,
// and starts munged, slurmctld and slurmd there as root, on free ports, with their state under
// the build tree. A sweep submitted with `trigait sweep --slurm` and merged with `trigait sweep
// collect` must give the same points as the same sweep run locally.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "scenario_test_util.h"

namespace {

using trigait_test::CommandResult;
using trigait_test::FreeLoopbackPort;
using trigait_test::OutDir;
using trigait_test::ReadJson;
using trigait_test::RunShell;
using trigait_test::RunTrigait;
using trigait_test::Scenario;

class SlurmTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string packages = std::string(TRIGAIT_TEST_OUT) + "/slurm_packages";
    root_ = packages + "/root";
    if (!std::filesystem::exists(root_ + "/usr/sbin/slurmctld-wlm")) {
      std::filesystem::create_directories(packages);
      const CommandResult fetch = RunShell(
          "cd " + packages + " && rm -f *.deb && apt-get download slurmctld slurmd slurm-client " +
          "slurm-wlm-basic-plugins munge libmunge2 libhwloc15 && for d in *.deb; do " +
          "dpkg-deb -x $d root; done");
      if (fetch.exit_status != 0) {
        problem_ = "could not take Slurm out of Debian's packages:\n" + fetch.output;
        return;
      }
    }
    // The daemons' folder, configuration and environment (the children inherit it).
    dir_ = OutDir("slurm_cluster");
    for (const char* sub : {"run", "state", "spool", "log"}) {
      std::filesystem::create_directories(dir_ + "/" + sub);
    }
    std::filesystem::permissions(dir_ + "/run", std::filesystem::perms::owner_all);
    const std::string libs =
        root_ + "/usr/lib/x86_64-linux-gnu:" + root_ + "/usr/lib/x86_64-linux-gnu/slurm-wlm";
    setenv("LD_LIBRARY_PATH", libs.c_str(), 1);
    setenv("SLURM_CONF", (dir_ + "/slurm.conf").c_str(), 1);
    setenv("PATH", (root_ + "/usr/bin:" + std::getenv("PATH")).c_str(), 1);
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    std::string hostname = host;
    hostname = hostname.substr(0, hostname.find('.'));
    const int controller_port = FreeLoopbackPort();
    const int node_port = FreeLoopbackPort();
    std::ofstream(dir_ + "/slurm.conf")
        << "ClusterName=trigait\nSlurmctldHost=" << hostname << "(127.0.0.1)\n"
        << "SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\n"
        << "AuthInfo=socket=" << dir_ << "/run/munge.socket\nCredType=cred/munge\n"
        << "PluginDir=" << root_ << "/usr/lib/x86_64-linux-gnu/slurm-wlm\n"
        << "StateSaveLocation=" << dir_ << "/state\nSlurmdSpoolDir=" << dir_ << "/spool\n"
        << "SlurmctldPidFile=" << dir_ << "/run/slurmctld.pid\n"
        << "SlurmdPidFile=" << dir_ << "/run/slurmd.pid\n"
        << "SlurmctldLogFile=" << dir_ << "/log/slurmctld.log\n"
        << "SlurmdLogFile=" << dir_ << "/log/slurmd.log\n"
        << "SlurmctldPort=" << controller_port << "\nSlurmdPort=" << node_port << "\n"
        << "ProctrackType=proctrack/pgid\nTaskPlugin=task/none\nSelectType=select/cons_tres\n"
        << "SelectTypeParameters=CR_CPU\nSchedulerType=sched/builtin\nMpiDefault=none\n"
        << "ReturnToService=2\nJobAcctGatherType=jobacct_gather/none\n"
        << "AccountingStorageType=accounting_storage/none\n"
        << "NodeName=" << hostname
        << " NodeAddr=127.0.0.1 CPUs=" << std::thread::hardware_concurrency() << " State=UNKNOWN\n"
        << "PartitionName=debug Nodes=" << hostname << " Default=YES MaxTime=INFINITE State=UP\n";
    const std::string sbin = root_ + "/usr/sbin/";
    const CommandResult start = RunShell(
        sbin + "mungekey --create --force --keyfile=" + dir_ + "/run/munge.key && chmod 600 " +
        dir_ + "/run/munge.key && " + sbin + "munged --force -S " + dir_ + "/run/munge.socket" +
        " --key-file=" + dir_ + "/run/munge.key --log-file=" + dir_ + "/log/munged.log" +
        " --pid-file=" + dir_ + "/run/munged.pid --seed-file=" + dir_ + "/run/munged.seed && " +
        sbin + "slurmctld-wlm -c && " + sbin + "slurmd-wlm -d " + sbin + "slurmstepd-wlm");
    if (start.exit_status != 0) {
      problem_ = "could not start munged, slurmctld and slurmd:\n" + start.output;
      return;
    }
    // Ready when the node is idle (up to 20 s).
    for (int attempt = 0; attempt < 40; ++attempt) {
      if (RunShell("sinfo -h -o %t").output.find("idle") != std::string::npos) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    problem_ =
        "the Slurm node did not come up:\n" + RunShell("sinfo; tail " + dir_ + "/log/*").output;
  }
  static void TearDownTestSuite() {
    if (dir_.empty()) return;
    // Jobs cancelled, the daemons asked to stop, then made to (within 5 s each).
    RunShell("scancel --user=root; scontrol shutdown");
    for (const char* daemon : {"slurmd", "slurmctld", "munged"}) {
      std::ifstream pid_file(dir_ + "/run/" + daemon + ".pid");
      int pid = 0;
      if (!(pid_file >> pid) || pid <= 0) continue;
      kill(pid, SIGTERM);
      for (int wait = 0; wait < 50 && kill(pid, 0) == 0; ++wait) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      if (kill(pid, 0) == 0) kill(pid, SIGKILL);
    }
  }
  void SetUp() override {
    if (!problem_.empty()) GTEST_FAIL() << problem_;
  }
  static std::string root_;
  static std::string dir_;
  static std::string problem_;
};
std::string SlurmTest::root_;
std::string SlurmTest::dir_;
std::string SlurmTest::problem_;

// The smoke study through a 3-task job array, collected, against the same study run locally:
// every point's status and metrics the same.
TEST_F(SlurmTest, ASweepThroughSlurmEqualsTheLocalOne) {
  const std::string local = OutDir("slurm_sweep_local");
  const std::string remote = OutDir("slurm_sweep_remote");
  const std::string sweep = Scenario("sweeps/smoke.yaml");
  ASSERT_EQ(RunTrigait("sweep " + sweep + " --out " + local).exit_status, 0);
  const CommandResult submit =
      RunTrigait("sweep " + sweep + " --out " + remote + " --slurm --tasks 3");
  ASSERT_EQ(submit.exit_status, 0) << submit.output;
  EXPECT_NE(submit.output.find("Submitted batch job"), std::string::npos) << submit.output;
  // Until the array is done (up to 3 minutes).
  for (int second = 0; second < 180; ++second) {
    if (RunShell("squeue -h").output.empty()) break;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  EXPECT_TRUE(RunShell("squeue -h").output.empty()) << RunShell("squeue").output;
  const CommandResult collect = RunTrigait("sweep collect " + remote);
  ASSERT_EQ(collect.exit_status, 0) << collect.output;
  EXPECT_NE(collect.output.find("6 points, 6 done, 3 with an error, 0 pending"), std::string::npos)
      << collect.output;
  const nlohmann::json a = ReadJson(local + "/sweep.json");
  const nlohmann::json b = ReadJson(remote + "/sweep.json");
  ASSERT_EQ(a["points"].size(), b["points"].size());
  for (std::size_t i = 0; i < a["points"].size(); ++i) {
    EXPECT_EQ(a["points"][i]["status"], b["points"][i]["status"]) << i;
    EXPECT_EQ(a["points"][i]["values"], b["points"][i]["values"]) << i;
    EXPECT_EQ(a["points"][i]["metrics"], b["points"][i]["metrics"]) << i;
  }
  // Each task ran its own slice into its own store.
  for (int task = 0; task < 3; ++task) {
    EXPECT_TRUE(
        std::filesystem::exists(remote + "/slurm/task_" + std::to_string(task) + "/sweep.db"))
        << task;
  }
  EXPECT_TRUE(std::filesystem::exists(remote + "/report.html"));
}

// --no-submit writes the script only; collect of a folder that is not a Slurm sweep's says so.
TEST_F(SlurmTest, TheScriptAloneAndABadCollect) {
  const std::string out = OutDir("slurm_script_only");
  const CommandResult write = RunTrigait("sweep " + Scenario("sweeps/smoke.yaml") + " --out " +
                                         out + " --slurm --no-submit --partition debug");
  ASSERT_EQ(write.exit_status, 0) << write.output;
  std::ifstream script(out + "/slurm/job.sh");
  std::stringstream text;
  text << script.rdbuf();
  EXPECT_NE(text.str().find("#SBATCH --array=0-5"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("#SBATCH --partition=debug"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("--slice ${SLURM_ARRAY_TASK_ID}/6"), std::string::npos) << text.str();
  const CommandResult bad = RunTrigait("sweep collect " + OutDir("not_a_sweep"));
  EXPECT_NE(bad.exit_status, 0);
  EXPECT_NE(bad.output.find("not a Slurm sweep's folder"), std::string::npos) << bad.output;
}

}  // namespace
