// Closed-loop sim node: loads a scenario, runs the plant in lockstep with the FSW and records every message.
//
// Step k: publish the sensors tagged k (over LCM one ADCS_FSW_SENSORS message: star tracker, tachometer, gyro);
// obtain the FSW's telemetry and wheel command tagged k (over LCM one ADCS_FSW_ANSWER, or ADCS_FSW_TLM and
// ADCS_WHEEL_CMD from a per-channel peer; in-process by calling the flight core through the same codec);
// apply the command over the FSW period; integrate to k+1. Over LCM a missing answer is re-requested by
// re-publishing the sensors of step k after a timeout, and the run aborts with kExitPeerDead after the
// configured number of retries. Every message of a step is written to the event log in the same order for
// both links, time-stamped with sim time, so an in-process log equals the LCM log byte for byte.
// With a gyro configured (sensors.gyro) ADCS_GYRO is published with the sensors of every step and logged
// right after ADCS_STAR_TRACKER.
// Run nonce (docs/security.md): each run draws 63 random bits (getrandom, the kernel's CSPRNG; never 0) as its
// run_id, sends it in CMD_START and the table, and tags every message with it. Over LCM an answer (command,
// telemetry, table status) with another run_id, or for a step after the one awaited, is refused and counted as
// foreign traffic (summary link_foreign); the FSW's own count comes with its telemetry (fsw_link_drops). Each
// re-publication after a timeout also re-sends CMD_START with the same run_id and the step awaited: a running
// FSW ignores it, a restarted one takes the run from it.
//
// usage: adcs_sim_node_<variant> SCENARIO [--link lcm|inproc] [--url URL] [--reply-url URL] [--log FILE]
//          [--log-channels CH,...] [--summary FILE] [--truth-bus] [--per-channel]
//          [--timeout-ms N] [--retries N] [--realtime X] [--print-fsw-table] [--progress] [--echo FILE]
//          [--allow-long-run] [--disk-margin-mb M]
// --truth-bus: publish ADCS_TRUTH on the link too (off by default: truth is no FSW input, the log has it).
// --per-channel: send the sensors of a step on ADCS_STAR_TRACKER, ADCS_WHEEL_TACH (and ADCS_GYRO) instead of one
//          ADCS_FSW_SENSORS message (for the PIL bridge, which takes only those); answers are taken in either form.
// --allow-long-run: accept a run of more than kMaxRunSteps FSW steps (10,000 s at 100 Hz; refused otherwise).
// --disk-margin-mb M: free space kept on the log's file system (default 16 MiB). After step 0 the log's bytes
//          per step give the size of the whole log: a run whose log would not fit with the margin is refused
//          (exit 9) before step 1; during the run, free space under the margin stops it (exit 8).
// Every write (log, summary; --echo too, exit 2) is checked (fwrite, fflush, ferror, fclose): a write error (disk
// full, a file size limit) stops the run with a one-line message and exit 8, never a truncated log behind exit 0.
// The node dies with its parent (Linux: PR_SET_PDEATHSIG), so a killed harness leaves no sim behind.
// --print-fsw-table: the FSW parameter table the scenario resolves to (docs/sim.md), validated by this
//          variant's core as at the start of a run (exit 4 when it refuses it), as TOML on stdout
//          (adcs_table_write_toml, id.version = the version it is sent with, id.crc32 = its CRC), then exit.
// --log-channels CH,...: write only these channels into the log (default: every channel); ADCS_FSW_TABLE and
//          ADCS_FSW_TABLE_STATUS are always written. The events kept keep their order; an unknown name is a
//          usage error.
// --echo FILE: every value the loader applied, as JSON (sim/scenario_echo.hpp, docs/sim.md), written once the
//          scenario has loaded, before the table is validated and anything runs (with a run or --print-fsw-table).
// exit:  0 done, 2 usage or scenario error, 3 LCM error, 4 FSW table refused (this variant or the FSW node), 5 FSW peer dead,
//        6 interrupted (SIGINT/SIGTERM), 7 the FSW runs another table than the run's and refuses it again (after a
//        restart of the FSW node the run's table is re-loaded and the steps it answered on another table are
//        counted: summary steps_off_table, table_reloads), 8 write error (or the disk nearly full), 9 not enough
//        free disk for the run's log; the log and the summary are complete up to the last step run.
#include <lcm/lcm.h>
#include <pthread.h>
#include <signal.h>
#include <sys/random.h>
#include <sys/statvfs.h>
#if defined(__linux__)
#include <sys/prctl.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <iterator>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

extern "C" {
#include "adcs_app_codec.h"
#include "adcs_app_table.h"
#include "adcs_table_meta.h"
#include "adcs_run_control_t.h"
#include "adcs_truth_t.h"
}

#include "sim/scenario.hpp"
#include "sim/scenario_echo.hpp"
#include "sim/simulation.hpp"

#include "event_log.hpp"

namespace {

using namespace adcs::node;  // the event log: Log, parse_channels, the channel indices kCh*

constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;
constexpr int kExitLcm = 3;
constexpr int kExitFswConfig = 4;
constexpr int kExitPeerDead = 5;
constexpr int kExitInterrupted = 6;
constexpr int kExitTableMismatch = 7;  // the FSW reported running another table than the run's (restarted node?)
constexpr int kExitWrite = 8;          // a write failed (log, summary, echo) or the disk got nearly full
constexpr int kExitNoSpace = 9;        // the run's log would not fit on its file system
constexpr int64_t kDiskCheckEvery = 1000;  // steps between two free-space checks during a run
constexpr std::int32_t kTableVersion = 1;  // content version of a scenario's table (the boot default is 0)

volatile std::sig_atomic_t g_signalled = 0;
void on_signal(int) { g_signalled = 1; }

struct Options {
  std::string scenario;
  std::string link = "lcm";
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string reply_url;  // FSW answers on this URL when set (see adcs_fsw_node --reply-url)
  std::string log_path;
  std::string summary_path;
  int timeout_ms = 200;
  int retries = 25;
  double realtime = 0.0;  // 0: as fast as possible; X > 0: sim time runs X times wall time
  bool print_fsw_table = false;
  // --truth-bus: truth on the bus too (for a live listener). Off by default: truth is not an FSW input and the
  // log gets it from the sim itself; on the bus it costs a send and a delivery per step.
  bool publish_truth = false;
  // --per-channel: the sensors on their own channels (ADCS_STAR_TRACKER, ADCS_WHEEL_TACH, ADCS_GYRO) instead of
  // one ADCS_FSW_SENSORS message per step: for a peer that takes only those (the PIL bridge).
  bool per_channel = false;
  bool progress = false;  // print "progress K N" lines on stdout (about 100 per run) for progress bars
  std::string echo_path;  // --echo: the applied values as JSON
  std::vector<std::string> log_channels;  // --log-channels: the channels logged (empty: all)
  bool allow_long_run = false;  // --allow-long-run: more than kMaxRunSteps steps
  double disk_margin_mb = 16.0;  // --disk-margin-mb: free space kept on the log's file system [MiB]
};

// s as a JSON string literal (quotes, backslashes and control characters escaped; UTF-8 passes through).
std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

// Free bytes for an unprivileged writer on the file system holding path's folder; -1 when unknown.
long long free_bytes(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  struct statvfs v {};
  if (statvfs(dir.c_str(), &v) != 0) return -1;
  return static_cast<long long>(v.f_bavail) * static_cast<long long>(v.f_frsize);
}

// Write text to path, checking every step (open, write, flush, close); "" on success, else why it failed.
std::string write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return std::strerror(errno);
  errno = 0;
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0 &&
                     !std::ferror(f);
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) return std::strerror(err != 0 ? err : (errno != 0 ? errno : EIO));
  return "";
}

std::string fmt_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

int64_t to_utime(double t) { return static_cast<int64_t>(std::llround(t * 1e6)); }

// The run nonce: 63 bits from the kernel's CSPRNG (getrandom, else /dev/urandom), never 0 (0 = no run). 0 when
// neither source answers: the caller refuses to run rather than use a guessable value.
int64_t draw_run_id() {
  for (int attempt = 0; attempt < 4; ++attempt) {
    std::uint64_t v = 0;
    bool ok = getrandom(&v, sizeof v, 0) == static_cast<ssize_t>(sizeof v);
    if (!ok) {
      std::ifstream f("/dev/urandom", std::ios::binary);
      ok = static_cast<bool>(f.read(reinterpret_cast<char*>(&v), sizeof v));
    }
    if (!ok) return 0;
    const auto id = static_cast<int64_t>(v & 0x7fffffffffffffffULL);
    if (id != 0) return id;
  }
  return 0;
}

struct Messages {
  adcs_truth_t truth{};
  adcs_star_tracker_t st{};
  adcs_wheel_tach_t tach{};
  bool has_gyro = false;
  adcs_gyro_t gyro{};
};

Messages make_messages(const adcs::sim::SensorFrame& s, const adcs::sim::TruthState& tr, int64_t run_id) {
  Messages m;
  const int64_t utime = to_utime(s.t);
  m.truth.utime = utime;
  m.truth.step = s.step;
  m.truth.run_id = run_id;
  for (int i = 0; i < 4; ++i) m.truth.q_BN[i] = tr.q_BN(i);
  for (int i = 0; i < 3; ++i) {
    m.truth.w_BN_B[i] = tr.w_BN_B(i);
    m.truth.tau_ext_B[i] = tr.tau_ext_B(i);
    m.truth.H_N[i] = tr.H_N(i);
  }
  m.truth.n_wheels = static_cast<int8_t>(tr.n_wheels);
  for (int i = 0; i < adcs::sim::kMaxWheels; ++i) m.truth.h_wheel_Nms[i] = tr.h_Nms[static_cast<size_t>(i)];

  m.st.utime = utime;
  m.st.step = s.step;
  m.st.run_id = run_id;
  m.st.sample_utime = to_utime(s.star.sample_time_s);
  for (int i = 0; i < 4; ++i) m.st.q_BN[i] = s.star.q_BN(i);
  for (int i = 0; i < 3; ++i) m.st.w_BN_B[i] = s.star.w_BN_B(i);
  m.st.status = static_cast<int8_t>(s.star.status);

  m.tach.utime = utime;
  m.tach.step = s.step;
  m.tach.run_id = run_id;
  m.tach.n_wheels = static_cast<int8_t>(s.tach.n_wheels);
  for (int i = 0; i < adcs::sim::kMaxWheels; ++i) {
    const auto j = static_cast<size_t>(i);
    m.tach.speed_rad_s[i] = s.tach.speed_rad_s[j];
    m.tach.h_Nms[i] = s.tach.h_Nms[j];
    m.tach.status[i] = (i < s.tach.n_wheels && s.tach.valid[j]) ? ADCS_WHEEL_TACH_T_STATUS_OK
                                                                 : ADCS_WHEEL_TACH_T_STATUS_NO_DATA;
  }
  m.has_gyro = s.gyro_enabled;
  m.gyro.utime = utime;
  m.gyro.step = s.step;
  m.gyro.run_id = run_id;
  for (int i = 0; i < 3; ++i) m.gyro.w_BN_B[i] = s.gyro_w_B(i);
  m.gyro.status = ADCS_GYRO_T_STATUS_VALID;
  return m;
}

// Receiving side of the LCM link: only answers of this run (run_id) for the step awaited are taken.
struct Rx {
  int64_t run_id = 0;
  int64_t want_step = -1;
  int32_t fsw_drops[ADCS_APP_DROP_SLOTS] = {};  // the FSW's link_drop_count of its last telemetry taken
  bool have_cmd = false, have_tlm = false;
  adcs_wheel_cmd_t cmd{};
  adcs_fsw_telemetry_t tlm{};
  bool have_table_status = false;
  adcs_fsw_table_status_t table_status{};
  int32_t want_table_crc = 0;
  int32_t drops[ADCS_APP_DROP_SLOTS] = {};
  void count(adcs_app_drop_t r) {  // as an int: a value outside the enumeration is not counted
    const int i = static_cast<int>(r);
    if (i >= 0 && i < ADCS_APP_DROP_SLOTS) drops[i]++;
  }
  long foreign() const { return static_cast<long>(drops[ADCS_APP_DROP_RUN_ID]) + drops[ADCS_APP_DROP_SEQUENCE]; }
  long fsw_foreign() const {
    return static_cast<long>(fsw_drops[ADCS_APP_DROP_RUN_ID]) + fsw_drops[ADCS_APP_DROP_SEQUENCE];
  }
};

void on_cmd(const lcm_recv_buf_t* rbuf, const char*, void* user) {
  auto* rx = static_cast<Rx*>(user);
  adcs_wheel_cmd_t m;
  adcs_app_drop_t r = adcs_app_decode_wheel_cmd(rbuf->data, rbuf->data_size, &m);
  if (r == ADCS_APP_DROP_NONE) r = adcs_app_reply_check(rx->run_id, rx->want_step, m.run_id, m.step);
  if (r != ADCS_APP_DROP_NONE) { rx->count(r); return; }
  rx->cmd = m;
  rx->have_cmd = true;
}

void on_tlm(const lcm_recv_buf_t* rbuf, const char*, void* user) {
  auto* rx = static_cast<Rx*>(user);
  adcs_fsw_telemetry_t m;
  adcs_app_drop_t r = adcs_app_decode_telemetry(rbuf->data, rbuf->data_size, &m);
  if (r == ADCS_APP_DROP_NONE) r = adcs_app_reply_check(rx->run_id, rx->want_step, m.run_id, m.step);
  if (r != ADCS_APP_DROP_NONE) { rx->count(r); return; }
  rx->tlm = m;
  rx->have_tlm = true;
}

// One message per step (ICD 3): telemetry and command of the step together.
void on_answer(const lcm_recv_buf_t* rbuf, const char*, void* user) {
  auto* rx = static_cast<Rx*>(user);
  static adcs_fsw_answer_t m;  // static: the answer is large; one receiver per process
  adcs_app_drop_t r = adcs_app_decode_answer(rbuf->data, rbuf->data_size, &m);
  if (r == ADCS_APP_DROP_NONE) r = adcs_app_reply_check(rx->run_id, rx->want_step, m.cmd.run_id, m.cmd.step);
  if (r != ADCS_APP_DROP_NONE) { rx->count(r); return; }
  rx->cmd = m.cmd;
  rx->tlm = m.tlm;
  rx->have_cmd = rx->have_tlm = true;
}

void on_table_status(const lcm_recv_buf_t* rbuf, const char*, void* user) {
  auto* rx = static_cast<Rx*>(user);
  adcs_fsw_table_status_t m;
  adcs_app_drop_t r = adcs_app_decode_table_status(rbuf->data, rbuf->data_size, &m);
  if (r == ADCS_APP_DROP_NONE && m.run_id != rx->run_id) r = ADCS_APP_DROP_RUN_ID;
  if (r != ADCS_APP_DROP_NONE) { rx->count(r); return; }
  if (m.crc32 != rx->want_table_crc || m.version != kTableVersion) return;  // an answer to another table
  rx->table_status = m;
  rx->have_table_status = true;
}

void publish_control(lcm_t* lcm, int8_t command, int64_t step, int64_t utime, int64_t run_id) {
  adcs_run_control_t rc{};
  rc.utime = utime;
  rc.step = step;
  rc.run_id = run_id;
  rc.command = command;
  rc.icd_version = ADCS_RUN_CONTROL_T_ICD_VERSION;
  adcs_run_control_t_publish(lcm, "ADCS_RUN_CONTROL", &rc);
}

// Send the run's table and wait for the FSW's answer, re-sending after each timeout as for steps (each time after
// CMD_START of the run, from next_step: a node that missed it, or restarted, takes the run from it).
int load_table(lcm_t* lcm, lcm_t* lcm_rx, Rx& rx, const adcs_fsw_table_t& msg, const Options& opt,
               const std::string& file, int64_t next_step, int64_t utime) {
  rx.want_table_crc = msg.crc32;
  rx.have_table_status = false;
  for (int tries = 0; tries <= opt.retries && !rx.have_table_status; ++tries) {
    if (tries > 0) publish_control(lcm, ADCS_RUN_CONTROL_T_CMD_START, next_step, utime, msg.run_id);
    adcs_fsw_table_t_publish(lcm, "ADCS_FSW_TABLE", &msg);
    bool timed_out = false;
    while (!rx.have_table_status && !timed_out && !g_signalled) {
      const int r = lcm_handle_timeout(lcm_rx, opt.timeout_ms);
      if (r < 0) return kExitLcm;
      timed_out = (r == 0);
    }
    if (g_signalled) return kExitInterrupted;
  }
  if (!rx.have_table_status) {
    std::cerr << "adcs_sim_node: FSW peer dead: no answer to the parameter table after " << opt.retries
              << " re-publications of " << opt.timeout_ms << " ms\n";
    return kExitPeerDead;
  }
  if (rx.table_status.status != ADCS_FSW_TABLE_STATUS_T_STATUS_ACCEPTED) {
    const adcs_table_diag_t d{rx.table_status.field, rx.table_status.element, rx.table_status.rule,
                              rx.table_status.value};
    char why[320];
    std::cerr << "adcs_sim_node: " << file << ": the FSW node refuses the table: "
              << adcs_table_diag_format(&d, why, sizeof why) << "\n";
    return kExitFswConfig;
  }
  return kExitOk;
}

// An option's number, the whole text, finite and within [lo, hi] (std::stoi and std::stod take "5x" as 5 and
// "inf", and their own errors name no option).
double number_opt(const char* name, const std::string& text, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < lo || v > hi) {
    throw std::runtime_error(std::string(name) + " needs a number in [" + fmt_double(lo) + ", " + fmt_double(hi) +
                             "], got '" + text + "'");
  }
  return v;
}

int int_opt(const char* name, const std::string& text, int lo, int hi) {
  const double v = number_opt(name, text, lo, hi);
  if (v != std::floor(v)) throw std::runtime_error(std::string(name) + " needs a whole number, got '" + text + "'");
  return static_cast<int>(v);
}

int parse_args(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* what) -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(std::string("missing value after ") + what);
      return argv[++i];
    };
    if (a == "--link") o.link = next("--link");
    else if (a == "--url") o.url = next("--url");
    else if (a == "--reply-url") o.reply_url = next("--reply-url");
    else if (a == "--log") o.log_path = next("--log");
    else if (a == "--summary") o.summary_path = next("--summary");
    else if (a == "--timeout-ms") o.timeout_ms = int_opt("--timeout-ms", next("--timeout-ms"), 1, 3600000);
    else if (a == "--retries") o.retries = int_opt("--retries", next("--retries"), 0, 1000000);
    else if (a == "--realtime") o.realtime = number_opt("--realtime", next("--realtime"), 0.0, 1e6);
    else if (a == "--print-fsw-table") o.print_fsw_table = true;
    else if (a == "--progress") o.progress = true;
    else if (a == "--echo") o.echo_path = next("--echo");
    else if (a == "--log-channels") o.log_channels = parse_channels(next("--log-channels"));
    else if (a == "--no-truth-bus") o.publish_truth = false;  // the default; kept for older scripts
    else if (a == "--truth-bus") o.publish_truth = true;
    else if (a == "--per-channel") o.per_channel = true;
    else if (a == "--allow-long-run") o.allow_long_run = true;
    else if (a == "--disk-margin-mb") o.disk_margin_mb = number_opt("--disk-margin-mb", next("--disk-margin-mb"), 0.0, 1e9);
    else if (!a.empty() && a[0] == '-') throw std::runtime_error("unknown option " + a);
    else if (o.scenario.empty()) o.scenario = a;
    else throw std::runtime_error("more than one scenario given: " + a);
  }
  if (o.scenario.empty()) throw std::runtime_error("no scenario given");
  if (o.link != "lcm" && o.link != "inproc") throw std::runtime_error("--link must be lcm or inproc");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__linux__)
  (void)prctl(PR_SET_PDEATHSIG, SIGKILL);  // die with the launcher: no sim outlives a killed harness
#endif
  std::signal(SIGXFSZ, SIG_IGN);  // a file size limit fails the write (EFBIG, reported) instead of killing us
  Options opt;
  adcs::sim::Scenario sc;
  try {
    parse_args(argc, argv, opt);
    sc = adcs::sim::load_scenario(opt.scenario);
  } catch (const std::exception& e) {
    std::cerr << "adcs_sim_node: " << e.what() << "\n"
              << "usage: adcs_sim_node SCENARIO [--link lcm|inproc] [--url URL] [--reply-url URL] [--log FILE]"
                 " [--log-channels CH,...] [--summary FILE] [--truth-bus] [--per-channel] [--progress]"
                 " [--timeout-ms N] [--retries N] [--realtime X] [--print-fsw-table] [--echo FILE]"
                 " [--allow-long-run] [--disk-margin-mb M]\n";
    return kExitUsage;
  }
  if (!sc.fsw_table) {
    std::cerr << "adcs_sim_node: " << sc.file << ": open-loop scenario ([openloop] without [fsw]): no FSW to run"
              << " (adcs_sim_openloop runs it)\n";
    return kExitUsage;
  }
  if (sc.fsw_steps() > adcs::sim::kMaxRunSteps && !opt.allow_long_run) {
    std::cerr << "adcs_sim_node: " << sc.file << ": 'simulation.duration_s' = " << sc.duration_s << " s is "
              << sc.fsw_steps() << " steps of " << sc.fsw_period_s << " s, above the maximum of "
              << adcs::sim::kMaxRunSteps << " (10000 s at 100 Hz): shorten it or pass --allow-long-run\n";
    return kExitUsage;
  }
  if (!opt.echo_path.empty()) {
    std::string json;
    try {
      json = adcs::sim::echo_json(sc);
    } catch (const std::exception& e) {
      std::cerr << "adcs_sim_node: " << e.what() << "\n";
      return kExitUsage;
    }
    const std::string why = write_file(opt.echo_path, json);
    if (!why.empty()) {
      std::cerr << "adcs_sim_node: cannot write " << opt.echo_path << ": " << why << "\n";
      return kExitUsage;  // --echo FILE is an option's value: a file that cannot be written is bad input
    }
  }
  const int64_t run_id = draw_run_id();
  if (run_id == 0) {
    std::cerr << "adcs_sim_node: cannot draw the run nonce (getrandom and /dev/urandom failed)\n";
    return kExitUsage;
  }

  // The run's table, as it goes on the link, and the in-process flight core loaded with it exactly as the FSW
  // node loads it (boot on the compiled-in table, then this one): in this numeric variant, before anything runs,
  // so a table the FSW would refuse never starts a run, over either link.
  static adcs_fsw_table_t table_msg;
  static adcs_fsw_table_status_t table_status;
  static adcs_fsw_params_t inactive;
  static adcs_fsw_state_t fsw;
  adcs_app_table_to_msg(&sc.fsw_table->image(), kTableVersion, 0, run_id, &table_msg);
  {
    static adcs_table_image_t img;
    adcs_table_id_t id;
    adcs_table_diag_t diag;
    adcs_cfg_uys1_image(&img);
    id.version = 0;
    id.crc = adcs_table_image_crc(&img);
    if (adcs_app_table_activate(&fsw, &inactive, &img, &id, &diag) != ADCS_OK ||
        adcs_app_table_from_msg(&table_msg, &img, &id, &diag) != ADCS_OK ||
        adcs_app_table_activate(&fsw, &inactive, &img, &id, &diag) != ADCS_OK) {
      char why[320];
      std::cerr << "adcs_sim_node: " << sc.file << ": the FSW (" << ADCS_VARIANT_NAME << ") refuses the table: "
                << adcs_table_diag_format(&diag, why, sizeof why) << "\n";
      return kExitFswConfig;
    }
    adcs_app_table_status(&table_msg, ADCS_FSW_TABLE_STATUS_T_STATUS_ACCEPTED, nullptr, &fsw, &table_status);
  }
  if (opt.print_fsw_table) {  // validated by this variant's core just above, as at the start of a run
    if (sc.fsw_table->write_toml(stdout, kTableVersion) != 0 || std::fflush(stdout) != 0) {
      std::cerr << "adcs_sim_node: cannot write the FSW table\n";
      return kExitUsage;
    }
    return kExitOk;
  }
  const bool inproc = (opt.link == "inproc");

  lcm_t* lcm = nullptr;     // sensors and run control out
  lcm_t* lcm_rx = nullptr;  // commands and telemetry in (== lcm without --reply-url)
  Rx rx;
  rx.run_id = run_id;
  if (!inproc) {
    lcm = lcm_create(opt.url.c_str());
    lcm_rx = opt.reply_url.empty() ? lcm : lcm_create(opt.reply_url.c_str());
    if (!lcm || !lcm_rx) {
      std::cerr << "adcs_sim_node: cannot open LCM URL " << (lcm ? opt.reply_url : opt.url) << "\n";
      return kExitLcm;
    }
    lcm_subscribe(lcm_rx, "ADCS_FSW_ANSWER", on_answer, &rx);
    lcm_subscribe(lcm_rx, "ADCS_WHEEL_CMD", on_cmd, &rx);
    lcm_subscribe(lcm_rx, "ADCS_FSW_TLM", on_tlm, &rx);
    lcm_subscribe(lcm_rx, "ADCS_FSW_TABLE_STATUS", on_table_status, &rx);
  }
  Log log(opt.log_path, opt.log_channels);
  if (!log.ok(opt.log_path)) { std::cerr << "adcs_sim_node: cannot write log " << opt.log_path << "\n"; return kExitUsage; }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  adcs::sim::Simulation sim(sc);
  if (lcm) {
    publish_control(lcm, ADCS_RUN_CONTROL_T_CMD_START, 0, 0, run_id);
    const int trc = load_table(lcm, lcm_rx, rx, table_msg, opt, sc.file, 0, 0);
    if (trc != kExitOk) {
      publish_control(lcm, ADCS_RUN_CONTROL_T_CMD_STOP, 0, 0, run_id);
      return trc;
    }
    table_status = rx.table_status;
  }
  log.write(kChTable, 0, table_msg);
  log.write(kChTableStatus, 0, table_status);

  const int64_t progress_every = std::max<int64_t>(1, sim.total_steps() / 100);
  const long long margin_bytes = static_cast<long long>(opt.disk_margin_mb * 1024.0 * 1024.0);
  const long long log_bytes0 = log.bytes();  // the table and its status: before step 0
  const auto wall0 = std::chrono::steady_clock::now();
  int rc = kExitOk;
  long retries_total = 0;
  long steps_off_table = 0;  // steps the FSW answered on another table than the run's
  long table_reloads = 0;    // times the run's table was sent again (after a restart of the FSW node)
  const int32_t no_drops[ADCS_APP_DROP_SLOTS] = {};
  static adcs_fsw_sensors_t sensors;  // the step's sensors as one message (reused: no per-step construction)
  long fsw_num_sat = -1;  // in-process core: its arithmetic saturation count (not in the telemetry); -1 over LCM
  while (!sim.done()) {
    if (g_signalled) { rc = kExitInterrupted; break; }
    const adcs::sim::SensorFrame& s = sim.sensors();
    const adcs::sim::TruthState tr = sim.truth();
    const Messages m = make_messages(s, tr, run_id);
    const int64_t k = s.step;
    adcs_wheel_cmd_t cmd{};
    adcs_fsw_telemetry_t tlm{};
    if (inproc) {
      adcs_fsw_in_t in;
      adcs_fsw_out_t out;
      adcs_app_sensors_to_in(&m.st, &m.tach, &in);
      if (m.has_gyro) adcs_app_gyro_to_in(&m.gyro, &in);
      adcs_fsw_step(&fsw, &in, &out);
      fsw_num_sat = out.num_sat_count;
      adcs_app_out_to_tlm(&out, k, m.st.utime, run_id, no_drops, &tlm);
      adcs_app_out_to_cmd(&out, k, m.st.utime, run_id, &cmd);
    } else {
      rx.want_step = k;
      rx.have_cmd = rx.have_tlm = false;
      int tries = 0;
      bool dead = false;
      while (!(rx.have_cmd && rx.have_tlm)) {
        if (tries == 0 || !(rx.have_cmd && rx.have_tlm)) {
          // a re-publication: CMD_START first, so that a restarted FSW node takes the run again (a running one
          // ignores its own run's CMD_START)
          if (tries > 0) publish_control(lcm, ADCS_RUN_CONTROL_T_CMD_START, k, m.st.utime, run_id);
          if (opt.publish_truth) adcs_truth_t_publish(lcm, "ADCS_TRUTH", &m.truth);
          if (opt.per_channel) {
            adcs_wheel_tach_t_publish(lcm, "ADCS_WHEEL_TACH", &m.tach);
            adcs_star_tracker_t_publish(lcm, "ADCS_STAR_TRACKER", &m.st);
            if (m.has_gyro) adcs_gyro_t_publish(lcm, "ADCS_GYRO", &m.gyro);
          } else {  // one message for the whole step: a send here and a wake-up there instead of two or three
            sensors.st = m.st;
            sensors.tach = m.tach;
            sensors.has_gyro = m.has_gyro ? 1 : 0;
            sensors.gyro = m.has_gyro ? m.gyro : adcs_gyro_t{};
            adcs_fsw_sensors_t_publish(lcm, "ADCS_FSW_SENSORS", &sensors);
          }
        }
        // Wait for both answers; a timeout without them means a re-publish.
        bool timed_out = false;
        while (!(rx.have_cmd && rx.have_tlm) && !timed_out && !g_signalled) {
          const int r = lcm_handle_timeout(lcm_rx, opt.timeout_ms);
          if (r < 0) { rc = kExitLcm; dead = true; break; }
          timed_out = (r == 0);
        }
        if (dead || g_signalled) break;
        if (timed_out) {
          ++retries_total;
          if (++tries > opt.retries) {
            std::cerr << "adcs_sim_node: FSW peer dead: no answer to step " << k << " after " << opt.retries
                      << " re-publications of " << opt.timeout_ms << " ms\n";
            rc = kExitPeerDead;
            dead = true;
            break;
          }
        }
      }
      if (dead) break;
      if (g_signalled) { rc = kExitInterrupted; break; }
      cmd = rx.cmd;
      tlm = rx.tlm;
      std::copy(std::begin(tlm.link_drop_count), std::end(tlm.link_drop_count), std::begin(rx.fsw_drops));
      if (tlm.table_crc32 != table_msg.crc32 || tlm.table_version != table_msg.version) {
        // The FSW answered step k on another table: a restarted FSW node is back on its boot table (or another
        // issuer loaded one). Re-load the run's table, as a ground loader would after a reboot, and count the
        // step: the summary says how many steps did not fly the run's table, so such a run never looks clean.
        ++steps_off_table;
        std::cerr << "adcs_sim_node: the FSW's telemetry of step " << k << " reports table v" << tlm.table_version
                  << " crc " << tlm.table_crc32 << ", not the run's v" << table_msg.version << " crc "
                  << table_msg.crc32 << " (FSW node restarted?): re-loading the run's table\n";
        const int trc = load_table(lcm, lcm_rx, rx, table_msg, opt, sc.file, k + 1, m.st.utime);
        if (trc != kExitOk) {
          rc = (trc == kExitFswConfig) ? kExitTableMismatch : trc;
          break;
        }
        ++table_reloads;
        log.write(kChTable, m.st.utime, table_msg);
        log.write(kChTableStatus, m.st.utime, rx.table_status);
      }
    }
    log.write(kChTruth, m.truth.utime, m.truth);
    log.write(kChTach, m.tach.utime, m.tach);
    log.write(kChStarTracker, m.st.utime, m.st);
    if (m.has_gyro) log.write(kChGyro, m.gyro.utime, m.gyro);
    log.write(kChTlm, tlm.utime, tlm);
    log.write(kChCmd, cmd.utime, cmd);
    if (!log.error().empty()) {
      std::cerr << "adcs_sim_node: cannot write log " << opt.log_path << " at step " << k << ": " << log.error()
                << "\n";
      rc = kExitWrite;
      break;
    }
    if (log.enabled() && (k == 0 || k % kDiskCheckEvery == 0)) {
      const long long free_b = free_bytes(opt.log_path);
      // After step 0: its bytes times the steps left is the rest of the log (every step logs the same events).
      const long long need = (k == 0) ? (log.bytes() - log_bytes0) * (sim.total_steps() - 1) : 0;
      if (free_b >= 0 && k == 0 && need + margin_bytes > free_b) {
        std::cerr << "adcs_sim_node: not enough disk for log " << opt.log_path << ": about " << need / 1048576.0
                  << " MiB needed (" << (log.bytes() - log_bytes0) << " bytes x " << sim.total_steps()
                  << " steps) + the margin of " << opt.disk_margin_mb << " MiB, " << free_b / 1048576.0
                  << " MiB free: free space, shorten the run or log fewer channels (--log-channels)\n";
        rc = kExitNoSpace;
        break;
      }
      if (free_b >= 0 && k > 0 && free_b < margin_bytes) {
        std::cerr << "adcs_sim_node: disk nearly full at step " << k << ": " << free_b / 1048576.0
                  << " MiB free for log " << opt.log_path << ", under the margin of " << opt.disk_margin_mb
                  << " MiB: run stopped\n";
        rc = kExitWrite;
        break;
      }
    }

    adcs::sim::WheelCommand wc;
    for (int i = 0; i < adcs::sim::kMaxWheels; ++i) {
      const auto j = static_cast<size_t>(i);
      wc.torque_Nm[j] = (i < cmd.n_wheels) ? cmd.torque_Nm[i] : 0.0;
      wc.enabled[j] = (i < cmd.n_wheels) && cmd.enabled[i] != 0;
    }
    sim.apply_command(wc);
    sim.advance();
    if (opt.progress && (sim.step() % progress_every == 0 || sim.done())) {
      std::printf("progress %lld %lld\n", static_cast<long long>(sim.step()),
                  static_cast<long long>(sim.total_steps()));
      std::fflush(stdout);
    }
    if (opt.realtime > 0.0) {
      const auto due = wall0 + std::chrono::duration<double>(sim.time() / opt.realtime);
      std::this_thread::sleep_until(due);
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (lcm) {
    publish_control(lcm, ADCS_RUN_CONTROL_T_CMD_STOP, sim.step(), to_utime(sim.time()), run_id);
    if (lcm_rx != lcm) lcm_destroy(lcm_rx);
    lcm_destroy(lcm);
  }

  if (!log.finish() && rc == kExitOk) {
    std::cerr << "adcs_sim_node: cannot write log " << opt.log_path << ": " << log.error() << "\n";
    rc = kExitWrite;
  }
  const long steps = static_cast<long>(sim.step());
  if (!opt.summary_path.empty()) {
    std::ostringstream f;
    f << "{\n  \"scenario\": " << json_string(sc.name) << ",\n  \"scenario_file\": " << json_string(sc.file)
      << ",\n  \"link\": " << json_string(opt.link) << ",\n  \"variant\": \"" << ADCS_VARIANT_NAME << "\",\n"
      << "  \"steps\": " << steps << ",\n  \"steps_planned\": " << sim.total_steps() << ",\n"
      << "  \"wall_s\": " << fmt_double(wall_s) << ",\n"
      << "  \"steps_per_s\": " << fmt_double(wall_s > 0 ? steps / wall_s : 0.0) << ",\n"
      << "  \"retries\": " << retries_total << ",\n  \"exit_code\": " << rc << ",\n"
      << "  \"table_crc32\": " << table_msg.crc32 << ",\n  \"table_version\": " << table_msg.version << ",\n"
      << "  \"steps_off_table\": " << steps_off_table << ",\n  \"table_reloads\": " << table_reloads << ",\n"
      << "  \"run_id\": " << run_id << ",\n"
      << "  \"fsw_num_sat_count\": " << (fsw_num_sat >= 0 ? std::to_string(fsw_num_sat) : std::string("null"))
      << ",\n"
      << "  \"link_drops\": [";
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) f << (i ? ", " : "") << rx.drops[i];
    f << "],\n  \"link_foreign\": " << rx.foreign() << ",\n  \"fsw_link_drops\": [";
    for (int i = 0; i < ADCS_APP_DROP_SLOTS; ++i) f << (i ? ", " : "") << rx.fsw_drops[i];
    f << "],\n  \"fsw_link_foreign\": " << rx.fsw_foreign() << "\n}\n";
    const std::string why = write_file(opt.summary_path, f.str());
    if (!why.empty()) {
      std::cerr << "adcs_sim_node: cannot write summary " << opt.summary_path << ": " << why << "\n";
      if (rc == kExitOk) rc = kExitWrite;
    }
  }
  if (rx.foreign() != 0 || rx.fsw_foreign() != 0) {
    std::cerr << "adcs_sim_node: FOREIGN TRAFFIC refused on the link: " << rx.foreign() << " answer(s) here, "
              << rx.fsw_foreign() << " message(s) by the FSW (another run's run_id, or out of sequence)\n";
  }
  std::cerr << "adcs_sim_node[" << opt.link << "]: " << steps << " of " << sim.total_steps() << " steps in "
            << wall_s << " s (" << (wall_s > 0 ? steps / wall_s : 0.0) << " steps/s), " << retries_total
            << " retries, exit " << rc << "\n";
  return rc;
}
