# cosil-bench: timings of the engine, the update and the environments (see docs/performance.md).
