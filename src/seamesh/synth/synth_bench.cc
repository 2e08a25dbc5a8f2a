// Synthetic sequence generation speed: scene build, one frame rendered
// (clean and with water), and the exact render alone.
#include <benchmark/benchmark.h>

#include "seamesh/synth/sequence.h"

namespace {

const seamesh::SynthSequence& sequence(const std::string& water) {
  static std::map<std::string, std::unique_ptr<seamesh::SynthSequence>> cache;
  auto& s = cache[water];
  if (!s) {
    seamesh::SynthOptions o;
    o.water = water;
    s = std::make_unique<seamesh::SynthSequence>(o);
  }
  return *s;
}

void BM_SceneBuild(benchmark::State& state) {
  for (auto _ : state) {
    seamesh::SynthOptions o;
    seamesh::SynthSequence s(o);
    benchmark::DoNotOptimize(s.scene().mesh.faces.data());
  }
}

void BM_RenderExact(benchmark::State& state) {
  const auto& s = sequence("none");
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s.render_exact(i++ % s.size()).depth_m.data);
  state.counters["faces"] = (double)s.scene().mesh.faces.size();
}

void BM_FrameClean(benchmark::State& state) {
  const auto& s = sequence("none");
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s.frame(i++ % s.size()).color.data);
}

void BM_FrameWater5(benchmark::State& state) {
  const auto& s = sequence("5");
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s.frame(i++ % s.size()).color.data);
}

}  // namespace

BENCHMARK(BM_SceneBuild)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_RenderExact)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_FrameClean)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_FrameWater5)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_MAIN();
