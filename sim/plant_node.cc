// plant_node.cc — scara-plant: the MuJoCo plant (sim/plant.h) as the machine's CAN nodes
// (Drive1, Drive2, FTSensor) on the bus of hil/bus/scara.dbc.  Protocol: docs/bus.md; command line:
// docs/scenarios.md ("the process contract") and `scara-plant --help`.
//
// On SYNC k the nodes advance the plant from SYNC k-1 to SYNC k with the Drive_Command of tick
// k-1 (the plant applies it sim.cmd_delay_us after SYNC k-1: the drive acts on receipt), sample
// (encoders, F/T DSP output) and answer with DriveN_Feedback and FT_Data (Alive = k mod 16).
// In lockstep the plant therefore advances exactly 1 ms per SYNC.  The ground truth at SYNC k
// goes to the truth log (LCM log, channel SCARA_TRUTH, simulated time stamps).  NMT start makes
// the nodes operational, NMT stop ends the process (exit 0).
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "plant.h"

extern "C" {
#include "affinity.h"
#include "buslog.h"
#include "canmsg.h"
#include "fault_inject.h"
#include "rtsched.h"
#include "scara_plant_truth_t.h"
#include "transport.h"
}

extern "C" int plant_node_main(int argc, char** argv, const char* const* foreign);
extern "C" void plant_node_request_stop(void);

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int sig) { g_stop = sig; }

constexpr const char* kTruthChannel = "SCARA_TRUTH";
constexpr int kMissingCmdLimit = 10;  // ticks without a command before the drives disable
constexpr unsigned kSyncCounterMax = 240;  // CANopen SYNC counter 1..240 (overflow value)
constexpr uint8_t kStateBootUp = 0, kStateStopped = 4, kStateOperational = 5, kStatePreOp = 127;

struct Opts {
  const char* transport = nullptr;
  const char* timing = "lockstep";
  const char* workpiece = nullptr;
  const char* workpiece_pose = nullptr;
  const char* truth_log = nullptr;
  const char* publish_truth = nullptr;  // --publish-truth: live LCM URL, or null
  unsigned long publish_every = 1;      // --publish-every: every N-th tick published
  const char* plant_config = nullptr;
  const char* start = nullptr;
  int elbow = 1;
  uint64_t seed = 1;
  long wait_ms = 5000;
  int cpu = -1;  // --cpu: the CPU to run on, or -1 (any)
  int rt_priority = 0;  // --rt-priority: SCHED_FIFO priority in real time, 0 = none
  hil_fault_t faults[HIL_MAX_FAULTS];
  int n_faults = 0;
};

void usage(FILE* f) {
  std::fprintf(
      f,
      "usage: scara-plant --transport SPEC --workpiece A..F|FILE [options]\n"
      "The MuJoCo plant as the machine's CAN nodes (Drive1, Drive2, FTSensor).\n\n"
      "  --transport SPEC          bus transport (required), one of:\n%s"
      "  --timing MODE             lockstep or realtime (the plant follows the SYNCs either way)\n"
      "  --workpiece NAME|FILE     paper workpiece A..F, or a workpiece file (.wp)\n"
      "  --workpiece-pose X,Y,YAW  paper workpiece pose [mm, mm, deg] (default: the paper's)\n"
      "  --start X,Y               start pose of the probe ball [m] (default: beside the\n"
      "                            workpiece, 5 mm off its surface)\n"
      "  --elbow 1|-1              elbow for the start pose (1)\n"
      "  --plant-config FILE       plant parameters (key = value; docs/plant.md)\n"
      "  --truth-log FILE          LCM log of the ground truth (channel SCARA_TRUTH)\n"
      "  --publish-truth URL       also publish the ground truth live on this LCM URL\n"
      "  --publish-every N         publish only the ticks that are multiples of N (1)\n"
      "  --seed N                  noise seed (1)\n"
      "  --fault SPEC              inject KIND:FRAME:every=N:count=M:from=T_S into sent frames\n"
      "  --sync-timeout-ms MS      end with an error when no SYNC arrives for MS ms (5000)\n"
      "  --cpu N                   run on CPU N only (as taskset -c N); in lockstep the same\n"
      "                            CPU as the firmware's --cpu (docs/bus.md)\n"
      "  --rt-priority P           realtime: SCHED_FIFO priority P (1..99) where granted; real\n"
      "                            time always locks memory; prints what was requested and\n"
      "                            granted and, at the end, the SYNC latency (docs/realtime.md)\n"
      "  --help                    this text\n"
      "Exit status: 0 after NMT stop, 1 failure, 2 bad command line or configuration.\n",
      hil_transport_usage());
}

bool is_foreign(const char* a, const char* const* foreign) {
  for (int i = 0; foreign && foreign[i]; i++)
    if (std::strcmp(a, foreign[i]) == 0) return true;
  return false;
}

bool parse_pair(const char* s, int n, double* out) {
  const char* p = s;
  for (int i = 0; i < n; i++) {
    char* end = nullptr;
    errno = 0;
    out[i] = std::strtod(p, &end);
    if (errno || end == p || !std::isfinite(out[i])) return false;
    if (i + 1 < n) {
      if (*end != ',') return false;
      p = end + 1;
    } else if (*end != '\0') {
      return false;
    }
  }
  return true;
}

// 0 ok, 1 help, 2 usage error
int parse_args(int argc, char** argv, const char* const* foreign, Opts* o) {
  for (int i = 1; i < argc; i++) {
    const char* a = argv[i];
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      usage(stdout);
      return 1;
    }
    if (std::strncmp(a, "--", 2) != 0) {
      std::fprintf(stderr, "scara-plant: unexpected argument '%s' (see --help)\n", a);
      return 2;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "scara-plant: option %s needs a value (see --help)\n", a);
      return 2;
    }
    const char* v = argv[++i];
    if (!std::strcmp(a, "--transport")) {
      o->transport = v;
    } else if (!std::strcmp(a, "--timing")) {
      if (std::strcmp(v, "lockstep") && std::strcmp(v, "realtime")) {
        std::fprintf(stderr, "scara-plant: --timing '%s': expected lockstep or realtime\n", v);
        return 2;
      }
      o->timing = v;
    } else if (!std::strcmp(a, "--workpiece")) {
      o->workpiece = v;
    } else if (!std::strcmp(a, "--workpiece-pose")) {
      double t[3];
      if (!parse_pair(v, 3, t)) {
        std::fprintf(stderr, "scara-plant: --workpiece-pose '%s': expected X_MM,Y_MM,YAW_DEG\n", v);
        return 2;
      }
      o->workpiece_pose = v;
    } else if (!std::strcmp(a, "--start")) {
      double t[2];
      if (!parse_pair(v, 2, t)) {
        std::fprintf(stderr, "scara-plant: --start '%s': expected X_M,Y_M\n", v);
        return 2;
      }
      o->start = v;
    } else if (!std::strcmp(a, "--elbow")) {
      if (std::strcmp(v, "1") && std::strcmp(v, "-1")) {
        std::fprintf(stderr, "scara-plant: --elbow '%s': expected 1 or -1\n", v);
        return 2;
      }
      o->elbow = std::atoi(v);
    } else if (!std::strcmp(a, "--plant-config")) {
      o->plant_config = v;
    } else if (!std::strcmp(a, "--truth-log")) {
      o->truth_log = v;
    } else if (!std::strcmp(a, "--publish-truth")) {
      o->publish_truth = v;
    } else if (!std::strcmp(a, "--publish-every")) {
      char* end = nullptr;
      errno = 0;
      const unsigned long n = std::strtoul(v, &end, 10);
      if (errno || *end || v[0] == '-' || n < 1 || n > 1000000) {
        std::fprintf(stderr, "scara-plant: --publish-every '%s': expected an integer 1..1000000\n", v);
        return 2;
      }
      o->publish_every = n;
    } else if (!std::strcmp(a, "--seed")) {
      char* end = nullptr;
      errno = 0;
      const unsigned long long s = std::strtoull(v, &end, 10);
      if (errno || *end || v[0] == '-' || v[0] == '\0') {
        std::fprintf(stderr, "scara-plant: --seed '%s': expected a non-negative integer\n", v);
        return 2;
      }
      o->seed = s;
    } else if (!std::strcmp(a, "--sync-timeout-ms")) {
      char* end = nullptr;
      const long w = std::strtol(v, &end, 10);
      if (*end || w < 1 || w > 600000) {
        std::fprintf(stderr, "scara-plant: --sync-timeout-ms '%s': expected an integer 1..600000\n", v);
        return 2;
      }
      o->wait_ms = w;
    } else if (!std::strcmp(a, "--rt-priority")) {
      char* end = nullptr;
      errno = 0;
      const long p = std::strtol(v, &end, 10);
      if (errno || *end || end == v || p < 1 || p > 99) {
        std::fprintf(stderr, "scara-plant: --rt-priority '%s': expected an integer 1..99\n", v);
        return 2;
      }
      o->rt_priority = (int)p;
    } else if (!std::strcmp(a, "--cpu")) {
      char msg[128];
      if (hil_parse_cpu(v, &o->cpu, msg, sizeof msg) != 0) {
        std::fprintf(stderr, "scara-plant: %s\n", msg);
        return 2;
      }
    } else if (!std::strcmp(a, "--fault")) {
      char err[512];
      if (o->n_faults >= HIL_MAX_FAULTS) {
        std::fprintf(stderr, "scara-plant: more than %d --fault options\n", HIL_MAX_FAULTS);
        return 2;
      }
      if (hil_fault_parse(v, &o->faults[o->n_faults], err, sizeof err) != 0) {
        std::fprintf(stderr, "scara-plant: --fault: %s\n", err);
        return 2;
      }
      const canmsg_info_t* mi = canmsg_info((uint32_t)canmsg_find(o->faults[o->n_faults].can_id));
      if (!std::strcmp(mi->sender, "Controller")) {
        std::fprintf(stderr, "scara-plant: --fault %s: frame %s is sent by the controller, not "
                             "by the plant's nodes\n", v, mi->name);
        return 2;
      }
      o->n_faults++;
    } else if (is_foreign(a, foreign)) {
      // an option of the other program on a shared command line (SIL)
    } else {
      std::fprintf(stderr, "scara-plant: unknown option '%s' (see --help)\n", a);
      return 2;
    }
  }
  if (!o->transport) {
    std::fprintf(stderr, "scara-plant: --transport is required (see --help)\n");
    return 2;
  }
  if (!o->workpiece) {
    std::fprintf(stderr, "scara-plant: --workpiece is required (A..F or a .wp file)\n");
    return 2;
  }
  return 0;
}

int64_t now_mono_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

class Node {
 public:
  Node(const Opts& o, scara::Plant& plant, hil_transport_t* bus, hil_lcmlog_t* truth, lcm_t* pub)
      : o_(o), plant_(plant), bus_(bus), truth_(truth), pub_(pub) {
    for (auto& s : e2e_) can_e2e_init(&s);
    std::memcpy(faults_, o.faults, sizeof faults_);
  }

  // 0 after NMT stop, 1 on failure
  int run() {
    int64_t last_hb = -1000000;
    int64_t last_sync = now_mono_us();
    if (send_heartbeats(kStateBootUp) != 0) return 1;
    for (;;) {
      if (g_stop) {
        std::fprintf(stderr, "scara-plant: stopped by signal after %" PRIu64 " SYNCs\n", syncs_);
        return 1;
      }
      const int64_t now = now_mono_us();
      if (!operational_ && now - last_hb >= 100000) {
        if (send_heartbeats(kStatePreOp) != 0) return 1;
        last_hb = now;
      }
      if (operational_ && now - last_sync > (int64_t)o_.wait_ms * 1000) {
        std::fprintf(stderr, "scara-plant: no SYNC for %ld ms on %s after tick %" PRIu64
                             ": the controller has stopped\n",
                     o_.wait_ms, hil_transport_name(bus_), tick_);
        return 1;
      }
      hil_can_frame_t f;
      const int rc = hil_transport_recv(bus_, &f, operational_ ? 100000 : 20000);
      if (rc < 0) {
        std::fprintf(stderr, "scara-plant: %s\n", hil_transport_error(bus_));
        return 1;
      }
      if (rc == 0) continue;
      const int idx = canmsg_find(f.id);
      if (idx < 0) {
        bad_++;
        continue;
      }
      can_e2e_status_t es;
      if (idx == CANMSG_IDX_NMT) {
        // CANopen NMT (no E2E): a frame of another length or an unknown command is not obeyed
        canmsg_nmt_t m;
        if (canmsg_nmt_decode(&m, f.data, f.len, &e2e_[idx], &es) != CANMSG_OK) {
          bad_++;
          continue;
        }
        if (m.node != 0 && (m.node < 2 || m.node > 4)) continue;
        if (m.command == CANMSG_NMT_COMMAND_START && !operational_) {
          operational_ = true;
          last_sync = now_mono_us();
          if (send_heartbeats(kStateOperational) != 0) return 1;
          std::printf("scara-plant: operational on %s\n", hil_transport_name(bus_));
          std::fflush(stdout);
        } else if (m.command == CANMSG_NMT_COMMAND_START) {
          // already operational (e.g. a restarted controller): say so again
          if (send_heartbeats(kStateOperational) != 0) return 1;
        } else if (m.command == CANMSG_NMT_COMMAND_STOP) {
          if (send_heartbeats(kStateStopped) != 0) return 1;
          std::printf("scara-plant: NMT stop after %" PRIu64 " SYNCs (%.3f s simulated); "
                      "frames rejected %" PRIu64 ", commands missing %" PRIu64 "\n",
                      syncs_, plant_.truth().t, bad_, cmd_missing_);
          if (realtime_) hil_lat_print(stdout, "scara-plant", "SYNC latency", &lat_);
          return 0;
        }
      } else if (idx == CANMSG_IDX_SYNC) {
        // CANopen SYNC, counter 1..240 = (tick mod 240) + 1: the tick is counted from it
        canmsg_sync_t m;
        if (canmsg_sync_decode(&m, f.data, f.len, &e2e_[idx], &es) != CANMSG_OK) {
          bad_++;
          continue;
        }
        if (!operational_) continue;
        uint64_t tick = (uint64_t)(m.counter - 1u);
        if (syncs_ > 0) {
          const unsigned d = (m.counter + kSyncCounterMax - sync_counter_) % kSyncCounterMax;
          if (d == 0) {  // the same counter again: a repeated (stale) SYNC is not obeyed
            bad_++;
            continue;
          }
          tick = tick_ + d;  // d - 1 SYNCs lost
        }
        sync_counter_ = m.counter;
        last_sync = now_mono_us();
        if (on_sync((uint32_t)tick) != 0) return 1;
      } else if (idx == CANMSG_IDX_DRIVE_COMMAND) {
        canmsg_drive_command_t m;
        if (canmsg_drive_command_decode(&m, f.data, f.len, &e2e_[idx], &es) != CANMSG_OK) {
          bad_++;
          continue;
        }
        cmd_ = m;
        have_cmd_ = true;
        // the command for the interval up to the next SYNC: advance now (the controller sends
        // the next SYNC right after it in lockstep, and the physics overlaps its logging)
        if (syncs_ > 0 && !advanced_ && m.alive == (uint8_t)(tick_ & 15u) &&
            missing_run_ < kMissingCmdLimit) {
          missing_before_ = missing_run_;
          advance(true);
          advanced_ = true;
        }
      }
      // heartbeats of the controller: nothing to do
    }
  }

 private:
  // Real time: the SYNC's arrival against its ideal instant.  The firmware starts its 1 kHz
  // grid on a whole millisecond of CLOCK_MONOTONIC (shared by the processes of one machine), so
  // SYNC k is due at E + k ms with E a whole millisecond: E is the earliest arrival seen
  // (t - k ms) rounded down to the millisecond (docs/realtime.md).
  void note_sync(int64_t t_us, uint32_t tick) {
    const int64_t x = t_us - (int64_t)tick * 1000;
    if (!have_anchor_ || x < anchor_) {
      anchor_ = x;
      have_anchor_ = true;
    }
    const int64_t e = anchor_ - (((anchor_ % 1000) + 1000) % 1000);
    hil_lat_add(&lat_, x - e, 1000);
  }

  int send(uint32_t id, const uint8_t* data, uint8_t len) {
    hil_can_frame_t f;
    std::memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.flags = HIL_CAN_FD | HIL_CAN_BRS;
    std::memcpy(f.data, data, len);
    // through the frame faults (dropped, spoiled, held and sent later: hil/bus/fault_inject.h)
    return hil_fault_send(faults_, o_.n_faults, &f, tick_, &Node::emit_frame, this);
  }

  static int emit_frame(void* ctx, const hil_can_frame_t* f) {
    Node* p = static_cast<Node*>(ctx);
    if (p->batching_ && p->n_batch_ < kBatchMax) {
      p->batch_[p->n_batch_++] = *f;
      return 0;
    }
    if (hil_transport_send(p->bus_, f) != 0) {
      std::fprintf(stderr, "scara-plant: %s\n", hil_transport_error(p->bus_));
      return -1;
    }
    return 0;
  }

  // The answers to a SYNC go out together (one wake-up of the controller on loopback).
  int flush_batch() {
    batching_ = false;
    const int n = n_batch_;
    n_batch_ = 0;
    if (n > 0 && hil_transport_send_many(bus_, batch_, n) != 0) {
      std::fprintf(stderr, "scara-plant: %s\n", hil_transport_error(bus_));
      return -1;
    }
    return 0;
  }

  // The three nodes' CANopen heartbeats (one byte: the NMT state), as one burst (with the
  // answers to a SYNC when sent from on_sync): a listening controller hears all three or none.
  int send_heartbeats(uint8_t state) {
    uint8_t b[8];
    canmsg_heartbeat_drive1_t h1{state};
    canmsg_heartbeat_drive2_t h2{state};
    canmsg_heartbeat_ft_sensor_t h3{state};
    const bool own_burst = !batching_;
    batching_ = true;
    if (canmsg_heartbeat_drive1_encode(b, sizeof b, &h1) != CANMSG_OK ||
        send(CANMSG_HEARTBEAT_DRIVE1_ID, b, CANMSG_HEARTBEAT_DRIVE1_LEN) != 0)
      return -1;
    if (canmsg_heartbeat_drive2_encode(b, sizeof b, &h2) != CANMSG_OK ||
        send(CANMSG_HEARTBEAT_DRIVE2_ID, b, CANMSG_HEARTBEAT_DRIVE2_LEN) != 0)
      return -1;
    if (canmsg_heartbeat_ft_sensor_encode(b, sizeof b, &h3) != CANMSG_OK ||
        send(CANMSG_HEARTBEAT_FT_SENSOR_ID, b, CANMSG_HEARTBEAT_FT_SENSOR_LEN) != 0)
      return -1;
    return own_burst ? flush_batch() : 0;
  }

  // Advance from SYNC k-1 to SYNC k with the command computed in tick k-1 (matched: its alive
  // counter is k-1's; else the last command is held and counted missing).
  void advance(bool matched) {
    if (matched) {
      missing_run_ = 0;
    } else {
      cmd_missing_++;
      if (++missing_run_ > kMissingCmdLimit) {
        cmd_.enable1 = cmd_.enable2 = 0;  // drive watchdog: no command, no torque
      }
    }
    scara::DriveCommand dc[2] = {{cmd_.duty1, cmd_.enable1 != 0}, {cmd_.duty2, cmd_.enable2 != 0}};
    plant_.step_1ms(dc);
    applied_[0] = dc[0];
    applied_[1] = dc[1];
  }

  int on_sync(uint32_t tick) {
    if (realtime_) note_sync(now_mono_us(), tick);
    const uint8_t want = (uint8_t)((tick - 1u) & 15u);
    if (syncs_ > 0 && !advanced_) {
      advance(have_cmd_ && cmd_.alive == want);
    } else if (syncs_ > 0 && cmd_.alive != want) {
      // advanced on the command of tick k-1, but this SYNC is not k (a SYNC was lost): the
      // command does not belong to this interval after all; same physics (missing_run_ stayed
      // below the watchdog limit), same counting as without the early step
      cmd_missing_++;
      missing_run_ = missing_before_ + 1;
    }
    advanced_ = false;
    tick_ = tick;
    syncs_++;
    const scara::SensorSample& s = plant_.sample();
    const scara::GroundTruth& g = plant_.truth();
    const scara::PlantConfig& c = plant_.config();
    const uint8_t alive = (uint8_t)(tick & 15u);
    uint8_t b[8];
    batching_ = true;
    for (int j = 0; j < 2; j++) {
      double ma = g.current[j] * 1000.0;
      ma = ma > 32767 ? 32767 : ma < -32768 ? -32768 : ma;
      // a faulted drive (plant fault.drive_*) reports Fault and is not enabled
      const uint8_t dfault = (uint8_t)(plant_.drive_fault(j) ? 1 : 0);
      const uint8_t enabled = (uint8_t)(applied_[j].enable && !dfault ? 1 : 0);
      const uint8_t ilim = (uint8_t)(std::fabs(g.current[j]) >= c.drive[j].i_limit * 0.999 ? 1 : 0);
      if (j == 0) {
        canmsg_drive1_feedback_t m{0, alive, enabled, dfault, ilim, 0, s.enc[0], (int16_t)std::lround(ma)};
        if (canmsg_drive1_feedback_encode(b, sizeof b, &m) != CANMSG_OK ||
            send(CANMSG_DRIVE1_FEEDBACK_ID, b, CANMSG_DRIVE1_FEEDBACK_LEN) != 0)
          return -1;
      } else {
        canmsg_drive2_feedback_t m{0, alive, enabled, dfault, ilim, 0, s.enc[1], (int16_t)std::lround(ma)};
        if (canmsg_drive2_feedback_encode(b, sizeof b, &m) != CANMSG_OK ||
            send(CANMSG_DRIVE2_FEEDBACK_ID, b, CANMSG_DRIVE2_FEEDBACK_LEN) != 0)
          return -1;
      }
    }
    const uint8_t sat = (uint8_t)((s.force[0] == INT16_MAX || s.force[0] == INT16_MIN ||
                                   s.force[1] == INT16_MAX || s.force[1] == INT16_MIN) ? 1 : 0);
    canmsg_ft_data_t ft{0, alive, 1, sat, 0, s.force[0], s.force[1], (uint16_t)(s.dsp_index & 0xFFFFu)};
    if (canmsg_ft_data_encode(b, sizeof b, &ft) != CANMSG_OK ||
        send(CANMSG_FT_DATA_ID, b, CANMSG_FT_DATA_LEN) != 0)
      return -1;
    if (tick % 100u == 0 && send_heartbeats(kStateOperational) != 0) return -1;
    if (flush_batch() != 0) return -1;
    if ((truth_ || pub_) && write_truth(tick, g) != 0) return -1;
    return 0;
  }

  int write_truth(uint32_t tick, const scara::GroundTruth& g) {
    scara_plant_truth_t t;
    std::memset(&t, 0, sizeof t);
    const bool lockstep = std::strcmp(o_.timing, "lockstep") == 0;
    timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    t.utime = lockstep ? (int64_t)tick * 1000 : (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    t.tick = tick;
    t.t = g.t;
    for (int j = 0; j < 2; j++) {
      t.q[j] = g.q[j];
      t.qd[j] = g.qd[j];
      t.motor_angle[j] = g.motor_angle[j];
      t.motor_velocity[j] = g.motor_velocity[j];
      t.current[j] = g.current[j];
      t.motor_torque[j] = g.motor_torque[j];
      t.transmission_torque[j] = g.transmission_torque[j];
      t.friction_torque[j] = g.friction_torque[j];
      t.duty[j] = applied_[j].duty / 32768.0;
    }
    t.tip[0] = g.tip.x;
    t.tip[1] = g.tip.y;
    t.tip_vel[0] = g.tip_vel.x;
    t.tip_vel[1] = g.tip_vel.y;
    t.in_contact = g.in_contact;
    t.n_contacts = g.n_contacts;
    t.contact_force[0] = g.contact_force.x;
    t.contact_force[1] = g.contact_force.y;
    t.contact_point[0] = g.contact_point.x;
    t.contact_point[1] = g.contact_point.y;
    t.contact_normal[0] = g.contact_normal.x;
    t.contact_normal[1] = g.contact_normal.y;
    t.penetration = g.penetration;
    t.sensor_force_true[0] = g.sensor_force_true.x;
    t.sensor_force_true[1] = g.sensor_force_true.y;
    t.enable = (int8_t)((applied_[0].enable ? 1 : 0) | (applied_[1].enable ? 2 : 0));
    static uint8_t buf[2048];
    const int len = scara_plant_truth_t_encoded_size(&t);
    if (len <= 0 || len > (int)sizeof buf || scara_plant_truth_t_encode(buf, 0, len, &t) != len) {
      std::fprintf(stderr, "scara-plant: truth encoding failed\n");
      return -1;
    }
    if (truth_ && hil_lcmlog_write(truth_, kTruthChannel, buf, len, (int64_t)tick * 1000) != 0) {
      std::fprintf(stderr, "scara-plant: %s: write failed: %s\n", o_.truth_log, std::strerror(errno));
      return -1;
    }
    if (truth_ && tick % 200u == 0) hil_lcmlog_flush(truth_);
    // live view (docs/live-view.md): a lost datagram is no error, the log has every tick
    if (pub_ && tick % o_.publish_every == 0) (void)lcm_publish(pub_, kTruthChannel, buf, (unsigned)len);
    return 0;
  }

  const Opts& o_;
  scara::Plant& plant_;
  hil_transport_t* bus_;
  hil_lcmlog_t* truth_;
  lcm_t* pub_;
  hil_fault_t faults_[HIL_MAX_FAULTS];
  can_e2e_state_t e2e_[CANMSG_COUNT];
  bool operational_ = false;
  canmsg_drive_command_t cmd_{};
  bool have_cmd_ = false;
  int missing_run_ = 0, missing_before_ = 0;
  bool advanced_ = false;
  static constexpr int kBatchMax = 8;
  hil_can_frame_t batch_[kBatchMax];
  int n_batch_ = 0;
  bool batching_ = false;  // physics already advanced to the coming SYNC (on the command)
  scara::DriveCommand applied_[2] = {{0, false}, {0, false}};
  uint64_t tick_ = 0, syncs_ = 0, bad_ = 0, cmd_missing_ = 0;
  uint8_t sync_counter_ = 0;  // the last SYNC's counter
  const bool realtime_ = std::strcmp(o_.timing, "realtime") == 0;
  bool have_anchor_ = false;
  int64_t anchor_ = 0;
  hil_lat_t lat_{};  // real time: SYNC latency (note_sync)
};

}  // namespace

extern "C" void plant_node_request_stop(void) { g_stop = 1; }

extern "C" int plant_node_main(int argc, char** argv, const char* const* foreign) {
  static Opts o;
  o = Opts();
  const int pa = parse_args(argc, argv, foreign, &o);
  if (pa == 1) return 0;
  if (pa != 0) return 2;
  if (!foreign) {
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
  }
  try {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    if (o.plant_config) cfg = scara::load_config_file(o.plant_config, cfg);
    scara::Workpiece wp;
    const std::string w = o.workpiece;
    if (w.size() == 1 && w[0] >= 'A' && w[0] <= 'F') {
      if (o.workpiece_pose) {
        double p[3];
        parse_pair(o.workpiece_pose, 3, p);
        wp = scara::Workpiece::paper(w, scara::Workpiece::Pose{p[0] / 1000.0, p[1] / 1000.0, p[2]});
      } else {
        wp = scara::Workpiece::paper(w);
      }
    } else {
      if (o.workpiece_pose) {
        std::fprintf(stderr, "scara-plant: --workpiece-pose applies to the paper workpieces A..F; "
                             "a workpiece file (%s) carries its own pose\n", o.workpiece);
        return 2;
      }
      wp = scara::Workpiece::load(w);
    }
    scara::Plant plant(cfg, &wp);
    double q0[2];
    if (o.start) {
      double xy[2];
      parse_pair(o.start, 2, xy);
      if (!scara::ik(plant.geometry(), scara::Vec2{xy[0], xy[1]}, o.elbow, q0)) {
        std::fprintf(stderr, "scara-plant: --start %s: out of reach of the arm with elbow %d\n",
                     o.start, o.elbow);
        return 2;
      }
    } else {
      const scara::StartPose sp = scara::start_pose(wp, plant.geometry(), 0.0, 0.005, o.elbow,
                                                    cfg.ball_radius);
      q0[0] = sp.q[0];
      q0[1] = sp.q[1];
    }
    plant.reset(o.seed, q0);
    char err[1024];
    // before the transport: its threads (liblcm's receive thread) inherit policy and CPU; real
    // time: memory locked, SCHED_FIFO and the CPU where granted, and a line saying so
    if (std::strcmp(o.timing, "realtime") == 0) {
      // in scara-sil (foreign != null) the plant thread one below the firmware thread's priority
      // (both get the one --rt-priority): its physics step never holds up the tick
      hil_rt_grant_t g;
      (void)hil_rt_setup(foreign && o.rt_priority > 1 ? o.rt_priority - 1 : o.rt_priority, 1, o.cpu, &g);
      hil_rt_print(stdout, "scara-plant", &g);
    } else if (o.rt_priority > 0) {
      std::fprintf(stderr, "scara-plant: --rt-priority applies to --timing realtime only\n");
      return 2;
    } else if (o.cpu >= 0 && hil_pin_cpu(o.cpu, err, sizeof err) != 0) {
      std::fprintf(stderr, "scara-plant: %s\n", err);
      return 2;
    }
    hil_transport_t* bus = hil_transport_open(o.transport, err, sizeof err);
    if (!bus) {
      std::fprintf(stderr, "scara-plant: %s\n", err);
      return std::strncmp(err, "transport '", 11) == 0 ? 2 : 1;
    }
    hil_lcmlog_t* truth = nullptr;
    if (o.truth_log && !(truth = hil_lcmlog_open(o.truth_log, err, sizeof err))) {
      std::fprintf(stderr, "scara-plant: --truth-log %s\n", err);
      hil_transport_close(bus);
      return 2;
    }
    lcm_t* pub = nullptr;
    if (o.publish_truth && !(pub = lcm_create(o.publish_truth))) {
      std::fprintf(stderr, "scara-plant: --publish-truth %s: lcm_create failed\n", o.publish_truth);
      hil_lcmlog_close(truth);
      hil_transport_close(bus);
      return 2;
    }
    std::printf("scara-plant: transport %s, timing %s, workpiece %s, start q = (%.4f, %.4f) rad, "
                "seed %" PRIu64 "\n",
                hil_transport_name(bus), o.timing, wp.name().c_str(), q0[0], q0[1], o.seed);
    std::fflush(stdout);
    int rc;
    {
      Node node(o, plant, bus, truth, pub);
      rc = node.run();
    }
    if (pub) lcm_destroy(pub);
    hil_lcmlog_close(truth);
    hil_transport_close(bus);
    return rc;
  } catch (const scara::PlantError& e) {
    std::fprintf(stderr, "scara-plant: %s\n", e.what());
    return 2;
  }
}

#ifndef SCARA_SIL
int main(int argc, char** argv) { return plant_node_main(argc, argv, nullptr); }
#endif
