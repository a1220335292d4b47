# Sourced by two_threads.sh and two_builds.sh (not run by itself): BM_FullStep on the anchor bed, the
# core-to-core round trip, the boundary slab's handoff and the prefetcher's pull past the boundary, read from a
# kernels_bench binary.

# median_ms BINARY THREADS: the median real time (ms per 20 steps) of BM_FullStep on 3150 balls (3 repetitions
# of 0.5 s), and the median of the team's own time (us_team_per_step: claims, marks, leftover scans, reports;
# us of thread time per step)
median_ms() {
  "$1" --benchmark_filter="BM_FullStep/particles:3150/threads:$2/" --benchmark_repetitions=3 \
    --benchmark_min_time=0.5 --benchmark_report_aggregates_only=true 2>/dev/null | awk '/real_time_median/ {
      team = "?"; for (k = 1; k <= NF; ++k) if ($k ~ /^us_team_per_step=/) { split($k, v, "="); team = sprintf("%.1f", v[2]) }
      print $2, team }'
}

# round_trip_ns BINARY: one cache line handed back and forth between the two threads' cores (BM_CoreToCoreRoundTrip)
round_trip_ns() {
  "$1" --benchmark_filter='BM_CoreToCoreRoundTrip' --benchmark_min_time=0.3 2>/dev/null | awk '/^BM_CoreToCore/ {print $2}'
}

# slab_handoff_us BINARY: BM_SlabHandoff's time on 2 threads and on 1 (us; a 100-ball slab's 15 arrays handed
# between the two cores and back, against one thread making both passes)
slab_handoff_us() {
  "$1" --benchmark_filter='BM_SlabHandoff' --benchmark_min_time=0.3 2>/dev/null | awk '
    /threads:1\// {one = $2} /threads:2\// {two = $2} END {print two, one}'
}

# prefetch_overrun_us BINARY: BM_PrefetchOverrun's partner pass (us; 300 elements of 15 arrays right after a
# boundary) when the other thread's streams end at the boundary, and when they end 64 lines before it
prefetch_overrun_us() {
  "$1" --benchmark_filter='BM_PrefetchOverrun/gap_lines:(0|64)/' --benchmark_min_time=0.3 2>/dev/null | tr ' ' '\n' | awk '
    /^BM_PrefetchOverrun\/gap_lines:0\// {g = 0} /^BM_PrefetchOverrun\/gap_lines:64\// {g = 64}
    /^us_partner_pass=/ {split($0, v, "="); if (g == 0) at = v[2]; else away = v[2]}
    END {printf "%.2f %.2f\n", at, away}'
}
