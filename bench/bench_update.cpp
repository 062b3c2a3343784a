// cosil-bench update: one full update of the spec's architecture (docs/algorithms.md §1.5, §3.1–§3.4) for any
// method of the method table: cosil and sac are the computation of ../shared/bench/torch_cosil_update.py, td3
// and dagger that of bench/torch_method_update.py, with the same flags. The FLOPs are counted as the products run
// (COSIL_COUNT_FLOPS), i.e. those cosil actually performs: no padded slots.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "cosil/learner/methods.hpp"
#include "cosil/replay/episode_replay.hpp"

namespace cosil::bench {

namespace {

struct Case {
  int T;
  double gamma, lr, alpha_lr, d_bar;
};

template <class Agent, class Obs>
int run_case(const Options& opt, const std::string& name, const Case& c) {
  using Space = typename Agent::Space;
  using Memory = typename Agent::Memory;
  const int threads = opt.integer("threads", 1, 256), warmup = opt.integer("warmup", 0, 1000), iters = opt.integer("iters", 1, 100000);
  const int B = opt.integer("batch", 1, 4096);
  const int T = opt.str("T") == "case" ? c.T : opt.integer("T", 1, 100000);
  const std::string lengths = opt.choice("lengths", {"full", "mix"});
  const std::string conv = opt.choice("conv", {"implicit", "packed"});
  const std::string products = opt.choice("products", {"cosil", "eigen"});
  const std::string cell = opt.choice("cell", {"fused", "eigen"});
  const std::string precision = opt.choice("precision", {"fp32", "bf16"});
  const std::string split = opt.choice("split", {"balanced", "even"});
  nn::set_num_threads(threads);
  nn::set_balanced_splits(split == "balanced");        // shares by the threads' measured speeds (cosil/nn/parallel.hpp)
  nn::set_bf16_products(precision == "bf16");          // bf16 operands, fp32 sums (cosil/nn/gemm_bf16.hpp)
  nn::set_implicit_convolutions(conv == "implicit");  // the convolutions' products (cosil/nn/conv_kernels.hpp)
  nn::set_eigen_products(products == "eigen");         // the other products (cosil/nn/gemm.hpp)
  nn::set_eigen_lstm_cell(cell == "eigen");            // the LSTM cell's element-wise work (cosil/nn/lstm_cell.hpp)
  LearnerConfig cfg;
  cfg.gamma = c.gamma;
  cfg.actor_lr = cfg.critic_lr = c.lr;
  cfg.alpha_lr = c.alpha_lr;
  cfg.target_divergence = c.d_bar;
  if constexpr (Obs::size == 84 * 84 * 3) {  // Block-Picking's widths (§3.1): CNNs of 128, action embedding 16
    cfg.observation_embedding = 128;
    cfg.action_embedding = 16;
  }
  const auto seed = static_cast<std::uint64_t>(opt.integer("seed", 0, 1 << 30));
  Agent agent = Agent::template for_observations<Obs>(cfg, seed);
  agent.reserve(B * (T + 1));
  Rng rng(seed + 1);
  // synthetic episodes as the PyTorch script draws them: random observations (grid codes for Minigrid),
  // actions, expert actions and rewards; an episode shorter than T ends with a termination
  EpisodeReplay<Obs, Space> replay(1L << 40);
  const int n_batches = warmup + iters;
  for (int e = 0; e < n_batches * B; ++e) {
    const int len = lengths == "full" ? T : static_cast<int>(rng.integer(std::max(1, T / 4), T));
    typename EpisodeReplay<Obs, Space>::EpisodeT ep;
    auto draw_obs = [&] {
      typename Obs::Observation o{};
      for (std::size_t j = 0; j < o.size(); ++j) {
        if constexpr (std::is_same_v<typename Obs::Scalar, std::uint8_t>) o[j] = static_cast<std::uint8_t>(rng.below(j % 3 == 0 ? 11 : j % 3 == 1 ? 6 : 3));
        else if constexpr (Obs::size == 84 * 84 * 3) o[j] = static_cast<float>(rng.uniform(0.0, 0.06));  // heights (m)
        else o[j] = static_cast<float>(rng.normal());
      }
      return o;
    };
    ep.begin(draw_obs(), Space::sample(rng));
    for (int t = 0; t < len; ++t) ep.record(Space::sample(rng), rng.normal(), len < T && t == len - 1, draw_obs(), Space::sample(rng));
    replay.add(std::move(ep));
  }
  std::vector<EpisodeBatch<float>> batches(static_cast<std::size_t>(n_batches));
  for (int i = 0; i < n_batches; ++i) {
    std::vector<std::size_t> idx;
    for (int b = 0; b < B; ++b) idx.push_back(static_cast<std::size_t>(i * B + b));
    replay.pack_episodes(idx, batches[static_cast<std::size_t>(i)]);
  }
  for (int i = 0; i < warmup; ++i) agent.update(batches[static_cast<std::size_t>(i)]);
  std::vector<double> times;
  double valid = 0;
  nn::madd_counter().store(0);
  const std::uint64_t handoffs0 = nn::thread_pool().handoffs();
  const CpuSample c0 = CpuSample::take();
  const double start = now_seconds();
  for (int i = warmup; i < n_batches; ++i) {
    const auto& b = batches[static_cast<std::size_t>(i)];
    const double t0 = now_seconds();
    agent.update(b);
    times.push_back(now_seconds() - t0);
    valid += static_cast<double>(b.transitions) / B;
  }
  const double wall = now_seconds() - start;
  const CpuSample c1 = CpuSample::take();
  const double flops = 2.0 * static_cast<double>(nn::madd_counter().load()) / iters;
  const double handoffs = static_cast<double>(nn::thread_pool().handoffs() - handoffs0) / iters;
  const double med = median(times);
  JsonLine j;
  j.field("bench", "update").field("case", name).field("method", opt.str("method"))
      .field("memory", Memory::name).field("threads", threads).field("T", T).field("B", B).field("lengths", lengths)
      .field("conv", conv)
      .field("conv_isa", conv == "implicit" ? nn::simd::isa_name(nn::simd::selected_isa<float>()) : "eigen-gebp")
      .field("products", products).field("precision", precision).field("split", split)
      .field("products_isa", precision == "bf16" ? "avx512-bf16" : products == "cosil" ? nn::simd::isa_name(nn::simd::selected_isa<float>()) : "build flags")
      .field("cell", std::string(Memory::name) != "lstm" ? "none" : cell == "fused" && nn::lstm_cell::fused<float>(128) ? "fused" : "eigen")
      .field("mean_valid_length", valid / iters).field("warmup", warmup).field("iters", iters)
      .field("ms_per_update", 1e3 * med).field("ms_min", 1e3 * *std::min_element(times.begin(), times.end()))
      .field("ms_max", 1e3 * *std::max_element(times.begin(), times.end())).field("gemm_flops_per_update", flops)
      .field("gemm_gflops_per_s", flops / med / 1e9)
      .field("thread1_speed", threads < 2 ? 1.0 : nn::split_balance(nn::SplitKind::products).speed(1) / nn::split_balance(nn::SplitKind::products).speed(0))
      .field("handoffs_per_update", handoffs)  // the pool's round trips (times cosil-bench peak's handoff_us)
      .field("other_load", other_load(c0, c1, wall))
      .field("build_flags", COSIL_BUILD_FLAGS);
  std::printf("%s\n", j.str().c_str());
  return 0;
}

/// The case's spaces and defaults, then the method table (cosil/learner/methods.hpp) for the agent type.
template <class Memory>
int dispatch(const Options& opt) {
  const std::string name = opt.choice("case", {"car-flag", "bumps-1d", "lunarlander-p", "minigrid-memory", "block-picking"});
  const std::string method = opt.str("method");
  using V3 = ObservationSpace<float, 3>;
  using V5 = ObservationSpace<float, 5>;
  using Grid = ObservationSpace<std::uint8_t, 7, 7, 3>;
  using Pixels = ObservationSpace<float, 84, 84, 3>;  // unpacked: the script's images are random in every channel
  auto run = [&]<class Space, class Obs>(const Case& c) {
    return with_method<Space, Memory>(method, [&]<class Agent>() { return run_case<Agent, Obs>(opt, name, c); });
  };
  if (name == "car-flag") return run.template operator()<Box<1>, V3>(Case{160, 0.9, 1e-3, 1e-3, 1.0});
  if (name == "bumps-1d") return run.template operator()<Discrete<4>, V3>(Case{100, 0.9, 3e-4, 1e-3, 1.0});
  if (name == "lunarlander-p") return run.template operator()<Box<2>, V5>(Case{160, 0.99, 3e-4, 3e-4, 0.1});
  if (name == "block-picking") return run.template operator()<Box<4>, Pixels>(Case{50, 0.99, 3e-4, 1e-3, 0.1});
  return run.template operator()<Discrete<3>, Grid>(Case{100, 0.99, 3e-4, 3e-4, 1.0});
}

}  // namespace

int update_main(int argc, char** argv) {
  const Options opt(argc, argv, 2,
                    {{"case", "car-flag"}, {"method", "cosil"}, {"memory", "lstm"}, {"lengths", "full"}, {"threads", "1"},
                     {"batch", "32"}, {"T", "case"}, {"conv", "implicit"}, {"products", "cosil"}, {"cell", "fused"}, {"precision", "fp32"}, {"split", "balanced"}, {"warmup", "3"}, {"iters", "20"}, {"seed", "0"}});
  if (opt.help()) {
    std::printf("cosil-bench update: one full update of a method of the method table (--method %s; cosil and sac vs\n"
                "torch_cosil_update.py, td3 and dagger vs bench/torch_method_update.py)\n%s",
                method_names().c_str(), opt.usage().c_str());
    return 0;
  }
  return opt.choice("memory", {"lstm", "gru"}) == "lstm" ? dispatch<memory::Lstm<128>>(opt) : dispatch<memory::Gru<128>>(opt);
}

}  // namespace cosil::bench
