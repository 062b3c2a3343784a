#!/usr/bin/env bash
# The README's main job: installs what the build needs, builds cosil's programs and runs the quick-start
# demonstration. Until the learner lands (issue #4) this is the custom-environment example: the two-step
# cue task played by a random policy and by the state expert.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)" --target example_custom_env
build/release/examples/example_custom_env
