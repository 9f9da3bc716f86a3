#!/usr/bin/env bash
# The main job at its small default size, from a fresh machine, end to end:
#   collect   the quick IM dataset of the built-in town (240 instances, 4 frames × 4 cameras, 96 px),
#             and a second one with another seed for the encoder alone
#   pretrain  the ResNet-18 encoder on the simulator's segmentation and affordances (2 epochs) of the
#             second set, the scored set's instances and cross-road test roads held out
#   features  every IM → its feature vector (2,048 at 96 px; 32,768 at 288 px)
#   curves    SE-ANN and SE-SVM on 1/6 … 6/6 of D_train, same-road and cross-road (F1 PNG + CSV)
#   export    both estimators as bundles, scored on their test split and on the whole dataset, and
#             calibrated on the world's own merges (four trips of seed 7: plumbing only)
#   plan      with the estimators the repository ships: those trained on the world's own merges
#             (checkpoints/glad-town-world-96px) drive the paper's service request through traffic
#             and two trips of the full simulation (seed 42; IMs rendered before merges, the bundles
#             run on them and priced by their own world calibration); the paper-preset ones
#             (checkpoints/glad-town-96px, trained by the perception run) are scored here on the
#             quick dataset and give the abstract simulation their μ
# Outputs: datasets/quick.h5, checkpoints/quick/{pretrain,features.h5,curves,bundles}, out/*.png.
# The quick size is about plumbing: 240 instances are far too few for good estimators (see README),
# which is why the planning steps use the shipped ones.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build -p glad -p collector -p trainer   # the dev profile: shared with the tests, dependencies fully optimised
. scripts/cargo-target.sh
B=$GLAD_TARGET/debug
Q=checkpoints/quick
S=checkpoints/glad-town-96px
W=checkpoints/glad-town-world-96px
mkdir -p out datasets "$Q"
rm -f datasets/quick.h5 datasets/quick-pretrain.h5
$B/glad-collect --preset quick --out datasets/quick.h5 --resume
$B/glad-collect --preset quick --seed 1042 --out datasets/quick-pretrain.h5 --resume
$B/glad-collect inspect datasets/quick.h5 --index 0 --png out/instance-0.png
$B/glad-train pretrain --data datasets/quick-pretrain.h5 --held-out datasets/quick.h5 --out "$Q/pretrain" --epochs 2 --resume
$B/glad-train features --data datasets/quick.h5 --encoder "$Q/pretrain/encoder.bpk" --out "$Q/features.h5" --resume
$B/glad-train curves --features "$Q/features.h5" --out "$Q/curves" --epochs 20
$B/glad-train export --features "$Q/features.h5" --encoder "$Q/pretrain/encoder.bpk" --out "$Q/bundles" --epochs 20
$B/glad-train eval --estimator "$Q/bundles/se-ann" --data datasets/quick.h5
$B/glad sim calibrate --trials 4 --estimator "$Q/bundles" --png out/calibration.png
$B/glad-train eval --estimator "$S/se-ann" --data datasets/quick.h5
$B/glad map --png out/map.png
$B/glad trial --seed 10 --png out/trial.png
$B/glad plan --png out/plan.png
$B/glad plan --estimator "$W" --png out/plan-driven.png
$B/glad sim abstract --trials 200 --estimator "$S" --png out/abstract.png
$B/glad sim full --trials 2 --estimator "$W" --png out/full.png
echo "dataset: datasets/quick.h5 · run: $Q · pictures: out/instance-0.png out/map.png out/trial.png out/plan.png out/plan-driven.png out/abstract.png out/calibration.png out/full.png $Q/curves/f1-curves.png $Q/pretrain/loss.png"
