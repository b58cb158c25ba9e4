#!/usr/bin/env bash
# Issue 2: random-rollout throughput beside brax at the sizes not yet
# measured (SIZES, default 16384,256,1), our fast default and the XML's solver.
source "$(dirname "$0")/common.sh"
if [ "${TINY:-0}" = 1 ]; then A=(--robots hopper --batch-sizes 2 --steps 3 --repeats 1 --no-brax --collect-batch-sizes ""); else A=(--batch-sizes ${SIZES:-16384,256,1} --repeats 2 --collect-batch-sizes 16384); fi
timeout $(left) python3 $R/benchmarks/throughput.py "${A[@]}" --out $O/throughput.json > $O/throughput.log 2>&1
tail -20 $O/throughput.log
finish
