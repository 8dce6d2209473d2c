// `mpirun -np N isc3 sweep FILE`: the training grid, then the evaluation grid of a sweep file dealt
// across MPI ranks (agents/sweep.hpp; docs/cluster.md). This file is the transport: each rank trains
// its share of the runs, all wait for all, each evaluates its share, rank 0 gathers the rows as text,
// agents/sweep merges them and writes the outputs. A rank that waits for the others sleeps (wait_idle).
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>

#ifdef ISC3_HAVE_MPI
#include <mpi.h>
#endif

#include "agents/sweep.hpp"
#include "capi/cli/commands.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"

namespace isc3::cli {

namespace {

#ifdef ISC3_HAVE_MPI
// Waits for a non-blocking collective by polling it every 20 ms. A rank that is done early sleeps here
// instead of spinning in a blocking collective (Open MPI busy-polls by default), so it leaves its core to
// the ranks still training or evaluating on the same machine.
void wait_idle(MPI_Request& request) {
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void barrier_idle() {
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  wait_idle(request);
}
#endif

// Every rank's payload on rank 0, in rank order (other ranks get an empty list).
std::vector<std::string> gather_payloads(const std::string& mine, int rank, int size) {
#ifdef ISC3_HAVE_MPI
  int len = int(mine.size());
  std::vector<int> lens(static_cast<size_t>(size)), offs(static_cast<size_t>(size));
  MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  int total = 0;
  if (rank == 0) {
    for (int i = 0; i < size; ++i) offs[size_t(i)] = total, total += lens[size_t(i)];
    all.resize(size_t(total));
  }
  MPI_Gatherv(mine.data(), len, MPI_CHAR, all.data(), lens.data(), offs.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<std::string> out;
  if (rank == 0)
    for (int i = 0; i < size; ++i) out.push_back(all.substr(size_t(offs[size_t(i)]), size_t(lens[size_t(i)])));
  return out;
#else
  (void)rank;
  (void)size;
  return {mine};
#endif
}

}  // namespace

int sweep(const Global& g0, const std::string& sweep_path) {
  int rank = 0, size = 1;
#ifdef ISC3_HAVE_MPI
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
#endif
  const std::string who = "sweep rank " + std::to_string(rank) + "/" + std::to_string(size);
  std::string error;
  SweepSpec sf;
  Config train_base;
  try {
    sf = read_sweep_file(sweep_path);
    Global g = g0;
    if (!sf.config_path.empty()) g.config_path = sf.config_path;
    sf.request.cfg = g.load_config();
    train_base = sf.request.cfg;
    if (sf.has_seed) sf.request.cfg.seed = sf.seed;
    if (sf.has_train) {
      const TrainShare t = train_share(train_base, sf.train, size_t(rank), size_t(size), who);
      std::fprintf(stderr, "%s: %lld runs trained, %lld finished before\n", who.c_str(), (long long)t.trained,
                   (long long)t.skipped);
    }
  } catch (const std::exception& e) {
    error = e.what();
  }
  // Every rank waits for every training run; a rank whose training failed sends its message, the
  // others skip the evaluation.
  int failed = error.empty() ? 0 : 1;
#ifdef ISC3_HAVE_MPI
  MPI_Request request;
  MPI_Iallreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD, &request);
  wait_idle(request);
#endif
  EvalResult res;
  if (!failed) {
    try {
      if (rank != 0) sf.request.trace_dir.clear();  // traces: rank 0 would need all tasks; only its own are written
      std::unique_ptr<Progress> prog;
      res = run_evaluation(sf.request, [&](int64_t done, int64_t total) {
        if (rank != 0) return;
        if (!prog) prog = std::make_unique<Progress>("sweep rank 0/" + std::to_string(size), total, "episodes");
        prog->update(done);
      }, size_t(rank), size_t(size));
      if (prog) prog->finish();
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
#ifdef ISC3_HAVE_MPI
  barrier_idle();  // every rank has evaluated its share
#endif
  const std::vector<std::string> payloads = gather_payloads(rank_payload(res.rows, error), rank, size);
  int rc = 0;
  if (rank == 0) {
    try {
      res.rows = merge_rank_payloads(payloads);
      const EvalOutputs o = write_eval_outputs(sf.out, res.rows, sf.tune, sf.tune_param, sf.tune_values,
                                               sf.has_train ? sf.train.runs() : std::vector<TrainRun>{});
      print_eval_outputs(o, res, sf.tune_param);
      std::printf("%zu rows from %d ranks\n", res.rows.size(), size);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isc3: %s\n", e.what());
      rc = 1;
    }
  }
#ifdef ISC3_HAVE_MPI
  MPI_Request done;
  MPI_Ibcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD, &done);
  wait_idle(done);
  MPI_Finalize();
#endif
  return rc;
}

}  // namespace isc3::cli
