// cosil-bench sequence: forward + backward of the recurrent actor's memory part, the same model and loss as
// ../shared/bench/torch_sequence_model.py:
//   x_k = [ReLU(Linear(act→8))(a_k), ReLU(Linear(obs→32))(o_k)] → LSTM(128) / GRU(128), zero initial state
//   y_k = Linear(128→out)(ReLU(Linear(128→128))(ReLU(Linear(128→128))(h_k)))
//   L = Σ_{valid k, b} Σ_j y_{k,b,j} C_{k,b,j};  gradients of every parameter and of the inputs o, a.
// cosil packs the batch, so padded slots are never computed; the reported FLOPs are those performed.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/nn/packed.hpp"
#include "cosil/nn/gru.hpp"
#include "cosil/nn/init.hpp"
#include "cosil/nn/lstm.hpp"
#include "cosil/nn/mlp.hpp"

namespace cosil::bench {

namespace {

using namespace cosil::nn;
using S = float;

struct Batch {
  std::vector<int> lengths;
  nn::PackedLayout layout;
  Matrix<S> obs, act, coef;
};

template <class Rnn>
struct SequenceModel {
  Mlp<S> act_emb, obs_emb, head;
  Rnn rnn;
  MlpWorkspace<S> act_ws, obs_ws, head_ws;
  RecurrentWorkspace<S> rnn_ws;
  Matrix<S> x, dx, dh, d_obs, d_act;

  SequenceModel(int obs, int act, int out, Rng& rng)
      : act_emb(act, {}, 8, true), obs_emb(obs, {}, 32, true), head(128, {128, 128}, out), rnn(40, 128) {
    init_pytorch_default(act_emb.layer(0), rng);
    init_pytorch_default(obs_emb.layer(0), rng);
    init_recurrent(rnn, rng);
    init_fan_in(head.layer(0), rng);
    init_fan_in(head.layer(1), rng);
    init_uniform(head.layer(2), 1e-3, rng);
  }

  /// One forward + backward; returns the seconds spent in the forward part.
  double step(const Batch& b) {
    const Index n = b.layout.total();
    const double t0 = now_seconds();
    reserve_cols(x, 40, n);
    act_emb.forward(b.act, act_ws);
    obs_emb.forward(b.obs, obs_ws);
    x.topRows(8).leftCols(n) = act_emb.output(act_ws);
    x.bottomRows(32).leftCols(n) = obs_emb.output(obs_ws);
    rnn.forward(b.layout, x.leftCols(n), rnn_ws);
    head.forward(rnn.output(rnn_ws), head_ws);
    const double t1 = now_seconds();
    for (auto* list : {&act_emb, &obs_emb, &head}) zero_grad(parameters_of<S>(*list));
    zero_grad(parameters_of<S>(rnn));
    reserve_cols(dh, 128, n);
    reserve_cols(dx, 40, n);
    reserve_cols(d_obs, b.obs.rows(), n);
    reserve_cols(d_act, b.act.rows(), n);
    MutRef<S> dh_ref = dh.leftCols(n), dx_ref = dx.leftCols(n), do_ref = d_obs.leftCols(n), da_ref = d_act.leftCols(n);
    head.backward(rnn.output(rnn_ws), head_ws, b.coef, &dh_ref);
    rnn.backward(b.layout, x.leftCols(n), rnn_ws, dh.leftCols(n), &dx_ref);
    act_emb.backward(b.act, act_ws, dx.topRows(8).leftCols(n), &da_ref);
    obs_emb.backward(b.obs, obs_ws, dx.bottomRows(32).leftCols(n), &do_ref);
    return t1 - t0;
  }
};

/// GEMM FLOPs (2·M·K·N per product) of one forward + backward as cosil performs it: R valid slots, the
/// recurrent product only where h_{t-1} ≠ 0 (R − B slots), input gradients of every layer (o and a too).
double performed_flops(double R, double B, int obs, int act, int out, int gates) {
  const double H = 128, W = 128;
  const double emb = 2.0 * (act * 8 + obs * 32), ih = 2.0 * 40 * gates * H, hh = 2.0 * H * gates * H;
  const double head = 2.0 * (H * W + W * W + W * out);
  return R * (emb + ih + head) + (R - B) * hh + R * (2 * emb + 2 * ih + 2 * head) + 2 * (R - B) * hh;
}

template <class Rnn>
int run(const Options& opt, const std::string& memory_name) {
  const int B = opt.integer("batch", 1, 4096), T = opt.integer("T", 1, 100000);
  const int obs = opt.integer("obs", 1, 100000), act = opt.integer("act", 1, 1000), out = opt.integer("out", 1, 1000);
  const int threads = opt.integer("threads", 1, 256), warmup = opt.integer("warmup", 0, 1000), iters = opt.integer("iters", 1, 100000);
  const std::string lengths_kind = opt.choice("lengths", {"full", "mix"});
  set_num_threads(threads);
  Rng rng(static_cast<std::uint64_t>(opt.integer("seed", 0, 1 << 30)));
  SequenceModel<Rnn> model(obs, act, out, rng);
  std::vector<Batch> batches(static_cast<std::size_t>(warmup + iters));
  for (auto& b : batches) {
    for (int i = 0; i < B; ++i)
      b.lengths.push_back(lengths_kind == "full" ? T : static_cast<int>(rng.integer(std::max(1, T / 4), T)));
    b.layout.assign(b.lengths);
    const Index n = b.layout.total();
    b.obs.resize(obs, n);
    b.act.resize(act, n);
    b.coef.resize(out, n);
    for (Index c = 0; c < n; ++c) {
      for (int j = 0; j < obs; ++j) b.obs(j, c) = static_cast<S>(rng.normal());
      for (int j = 0; j < act; ++j) b.act(j, c) = static_cast<S>(rng.uniform(-1, 1));
      for (int j = 0; j < out; ++j) b.coef(j, c) = static_cast<S>(rng.normal());
    }
  }
  for (int i = 0; i < warmup; ++i) model.step(batches[static_cast<std::size_t>(i)]);
  std::vector<double> total, forward;
  double flops = 0, valid = 0;
  nn::madd_counter().store(0);
  const CpuSample c0 = CpuSample::take();
  const double start = now_seconds();
  for (int i = warmup; i < warmup + iters; ++i) {
    const auto& b = batches[static_cast<std::size_t>(i)];
    const double t0 = now_seconds();
    forward.push_back(model.step(b));
    total.push_back(now_seconds() - t0);
    flops += performed_flops(b.layout.total(), B, obs, act, out, Rnn::gate_count);
    valid += static_cast<double>(b.layout.total()) / B;
  }
  const double wall = now_seconds() - start;
  const CpuSample c1 = CpuSample::take();
  flops /= iters;
  const double counted = 2.0 * static_cast<double>(nn::madd_counter().load()) / iters;
  const double med = median(total);
  JsonLine j;
  j.field("bench", "sequence").field("memory", memory_name).field("threads", threads).field("T", T).field("B", B)
      .field("obs", obs).field("act", act).field("out", out).field("lengths", lengths_kind)
      .field("mean_valid_length", valid / iters).field("warmup", warmup).field("iters", iters)
      .field("ms_per_iter", 1e3 * med).field("ms_min", 1e3 * *std::min_element(total.begin(), total.end()))
      .field("ms_max", 1e3 * *std::max_element(total.begin(), total.end())).field("ms_fwd_median", 1e3 * median(forward))
      .field("gemm_flops", counted).field("analytic_gemm_flops", flops).field("gemm_gflops_per_s", counted / med / 1e9)
      .field("other_load", other_load(c0, c1, wall)).field("build_flags", COSIL_BUILD_FLAGS);
  std::printf("%s\n", j.str().c_str());
  return 0;
}

}  // namespace

int sequence_main(int argc, char** argv) {
  const Options opt(argc, argv, 2,
                    {{"memory", "lstm"}, {"lengths", "full"}, {"threads", "1"}, {"batch", "32"}, {"T", "161"},
                     {"obs", "3"}, {"act", "1"}, {"out", "2"}, {"warmup", "3"}, {"iters", "20"}, {"seed", "0"}});
  if (opt.help()) {
    std::printf("cosil-bench sequence: forward + backward of embedders + LSTM/GRU(128) + MLP head [128, 128]\n%s",
                opt.usage().c_str());
    return 0;
  }
  const std::string memory = opt.choice("memory", {"lstm", "gru"});
  return memory == "lstm" ? run<nn::Lstm<S>>(opt, memory) : run<nn::Gru<S>>(opt, memory);
}

}  // namespace cosil::bench
