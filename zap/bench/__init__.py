"""Stage 9: benchmarks. ``zap.bench.suite`` builds the procedural assembly suite."""
