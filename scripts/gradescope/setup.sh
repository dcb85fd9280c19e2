#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image (Ubuntu):
# the agents' interpreter, and a check that the rlsuite binary of the zip runs here.
set -euo pipefail
apt-get install -y python3 python3-numpy
chmod +x /autograder/source/rlsuite /autograder/source/run_autograder
/autograder/source/rlsuite --version
