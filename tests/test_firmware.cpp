// SPDX-License-Identifier: BSD-3-Clause
// The Cortex-M4F firmware under QEMU: it runs to completion, its float results (printed as exact bit patterns)
// match the host's double-precision results to float tolerance, nothing of the heap or of exceptions is linked,
// and its size and per-solve instruction counts (from a QEMU single-step trace) are reported.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <utility>
#include <vector>

#include "inputs.hpp"

namespace {

std::string run(const std::string& cmd, int* status = nullptr) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  if (status) *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

const std::string qemu_cmd = std::string(COOPKIN_QEMU_ARM) +
                             " -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none"
                             " -semihosting-config enable=on,target=native -kernel " +
                             COOPKIN_FIRMWARE_ELF;

std::map<std::string, std::vector<float>> parse(const std::string& out) {
  std::map<std::string, std::vector<float>> m;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string name, hex;
    ls >> name;
    if (name != "qdot" && name != "qddot" && name != "q_ik" && name != "dq") continue;
    while (ls >> hex) {
      const std::uint32_t u = static_cast<std::uint32_t>(std::stoul(hex, nullptr, 16));
      float f;
      std::memcpy(&f, &u, 4);
      m[name].push_back(f);
    }
  }
  return m;
}

TEST(Firmware, RunsAndMatchesTheHostInDouble) {
  int status = -1;
  const std::string out = run("timeout 120 " + qemu_cmd + " 2>&1", &status);
  ASSERT_EQ(status, 0) << out;
  ASSERT_NE(out.find("firmware: done"), std::string::npos) << out;
  const auto m = parse(out);
  const auto cell = coopkin::models::powercube_cell<double>();
  const fw::Inputs<double> in;
  const fw::Results<double> r = fw::solve(cell, in);
  const std::pair<const char*, Eigen::Matrix<double, 6, 1>> expected[] = {
      {"qdot", r.qdot}, {"qddot", r.qddot}, {"q_ik", r.q_ik}, {"dq", r.dq}};
  for (const auto& [name, v] : expected) {
    ASSERT_EQ(m.count(name), 1u) << name << "\n" << out;
    const auto& got = m.at(name);
    ASSERT_EQ(got.size(), 6u);
    double worst = 0;
    for (int i = 0; i < 6; ++i) {
      const double err = std::fabs(double(got[std::size_t(i)]) - v(i)) / std::max(1.0, std::fabs(v(i)));
      worst = std::max(worst, err);
      EXPECT_LT(err, 2e-5) << name << "[" << i << "]: target " << got[std::size_t(i)] << ", host " << v(i);
    }
    std::printf("[ firmware ] %-6s max relative difference target float vs host double: %.2e\n", name, worst);
  }
}

TEST(Firmware, NoHeapNoExceptionsLinked) {
  const std::string syms = run(std::string(COOPKIN_ARM_NM) + " -C " + COOPKIN_FIRMWARE_ELF);
  ASSERT_FALSE(syms.empty());
  for (const char* bad : {" malloc", " free", " _sbrk", "operator new", "__cxa_", "_Unwind_", " calloc", " realloc"})
    EXPECT_EQ(syms.find(bad), std::string::npos) << bad << " is linked";
  const std::string size = run(std::string(COOPKIN_ARM_SIZE) + " " + COOPKIN_FIRMWARE_ELF);
  std::printf("[ firmware ] size:\n%s", size.c_str());
}

TEST(Firmware, InstructionsPerSolve) {
  // Single-step trace: one "Trace" line per executed instruction. The program prints a marker (one semihosting
  // call) before and after REPEAT = 10 calls of each solve; count instructions between markers. 51 semihosting
  // calls come first: the header, four result vectors (9 each), the statuses (6) and the hard paths' statuses (8).
  const std::string nm = run(std::string(COOPKIN_ARM_NM) + " " + COOPKIN_FIRMWARE_ELF + " | grep ' T semihost$'");
  ASSERT_GE(nm.size(), 8u);
  const std::string pc = nm.substr(0, 8);
  const std::string log = ::testing::TempDir() + "/coopkin_fw_trace.log";
  int status = -1;
  run("timeout 300 " + qemu_cmd + " -singlestep -d exec,nochain -D " + log + " > /dev/null 2>&1", &status);
  ASSERT_EQ(status, 0);
  const std::string counts =
      run("awk '{split($4,a,\"/\"); if (a[2]==\"" + pc +
          "\") { c++; line[c]=NR } } END { for (i=52;i<=62;i++) printf \"%d \", (line[i+1]-line[i])/10 }' " + log);
  std::remove(log.c_str());
  std::istringstream in(counts);
  // Each solve's count and a limit 1.5 times the count measured when docs/firmware.md's tables were written
  // (arm-none-eabi-g++ 12.2.1 -O2): QEMU's counts are exact, so a limit is a regression guard, not a timing.
  const std::pair<const char*, long> solves[] = {{"slave_velocity", 15000},
                                                 {"slave_acceleration", 21000},
                                                 {"slave_rates", 22000},
                                                 {"powercube_ik_nearest", 8000},
                                                 {"rmrc_step", 10000},
                                                 {"slave_rates_svd", 68000},
                                                 {"slave_rates_hold_scaled_svd", 130000},
                                                 {"dual_task_rates", 63000},
                                                 {"dual_task_rates_svd", 455000},
                                                 {"dual_task_rates_relative_first_svd", 160000},
                                                 {"dual_task_rates_hold_scaled_svd", 483000}};
  for (const auto& [n, limit] : solves) {
    long k = 0;
    ASSERT_TRUE(static_cast<bool>(in >> k)) << counts;
    EXPECT_GT(k, 500) << n;
    EXPECT_LT(k, limit) << n;
    std::printf("[ firmware ] %-36s %7ld instructions per call (Cortex-M4F, -O2)\n", n, k);
  }
}

}  // namespace
