#!/usr/bin/env bash
# The perception run: the largest leak-free pipeline this machine finishes, step by step, resumable.
#
#   collect    the scored dataset (paper preset, SCORED instances at SIZE px, seed SEED) and the
#              encoder's own dataset (PRETRAIN instances, seed SEED + 1000)
#   pretrain   the ResNet-18 encoder on segmentation + affordances of the encoder's dataset, the
#              scored set's instances and cross-road test roads held out, in stages of EPOCHS
#              (each stage's encoder is kept: encoder-eK.bpk)
#   features   the scored set through each stage's encoder
#   curves     SE-ANN and SE-SVM on 1/6 … 6/6 of D_train (earlier stages: 6/6 only), both splits,
#              with the merge direction, the perception ceiling beside them; for the last stage
#              also without the direction
#   export     both heads of the last stage as bundles (same-road split), with calibration and the
#              perception ceiling on the same test rows (`glad-train eval --estimator` reports both)
#   summary    RUN/summary.json: F1 / precision / recall per head, split and sixth, the ceiling, the
#              pretraining set, F1 at 6/6 against the pretraining budget, wall time per step
#
# Every step leaves RUN/steps/NAME.done (its wall seconds) and is skipped when that exists: rerun
# the same command after an interruption. Settings (environment):
#   RUN=runs/perception SIZE=96 SCORED=6000 PRETRAIN=6000 EPOCHS="1 2 4" BATCH=8 SEED=7
#   HEAD_EPOCHS=50 (SE-ANN epochs, the authors' 50)  STOP_AFTER=<step> (collect|pretrain|…)
#   LABEL_WEIGHT=0 (pretrain --label-weight: 0 = the authors' objective, segmentation + affordances;
#   W > 0 adds the pretraining set's own merge labels as a third target — still leak-free)
#   (curves and export split with seed 42, the split whose cross-road test roads pretraining holds out)
#   TRAIN_FEATURES=tch (the trainer's backend is the one it is built with: flex by default)
#   BIN=<cargo's target directory>/debug (the binaries; built here with the dev profile unless NO_BUILD=1)
set -euo pipefail
cd "$(dirname "$0")/.."
RUN=${RUN:-runs/perception}
SIZE=${SIZE:-96}
SCORED=${SCORED:-6000}
PRETRAIN=${PRETRAIN:-6000}
EPOCHS=${EPOCHS:-"1 2 4"}
BATCH=${BATCH:-8}
SEED=${SEED:-7}
HEAD_EPOCHS=${HEAD_EPOCHS:-50}
LABEL_WEIGHT=${LABEL_WEIGHT:-0}
STOP_AFTER=${STOP_AFTER:-}
if [ -z "${BIN:-}" ]; then . scripts/cargo-target.sh; BIN=$GLAD_TARGET/debug; fi
FEATURES=${TRAIN_FEATURES:-}

if [ "${NO_BUILD:-0}" != 1 ]; then
  bash scripts/setup.sh
  cargo build -p collector -p trainer ${FEATURES:+--features "$FEATURES"}
fi
mkdir -p "$RUN/steps"
echo "run: $RUN (size $SIZE px, scored $SCORED, pretrain $PRETRAIN, epoch stages: $EPOCHS, label weight $LABEL_WEIGHT, backend $("$BIN/glad-train" --version))"

# step NAME COMMAND…: runs COMMAND once, recording its wall time; skipped when already done
# (the steps of every perception driver: scripts/perception_steps.py).
step() { python3 scripts/perception_steps.py step "$RUN" "$@"; }
stop_after() { if [ "$STOP_AFTER" = "$1" ]; then echo "stopped after $1 (STOP_AFTER)"; exit 0; fi; }

SCORED_H5="$RUN/scored.h5"
PRETRAIN_H5="$RUN/pretrain.h5"
step collect-scored "$BIN/glad-collect" --preset paper --count "$SCORED" --image-size "$SIZE" \
  --seed "$SEED" --out "$SCORED_H5" --resume
step collect-pretrain "$BIN/glad-collect" --preset paper --count "$PRETRAIN" --image-size "$SIZE" \
  --seed "$((SEED + 1000))" --out "$PRETRAIN_H5" --resume
stop_after collect

# Pretraining in stages: each stage trains on to its epoch count (--resume continues from the
# newest checkpoint) and keeps that stage's encoder and its provenance record.
for e in $EPOCHS; do
  step "pretrain-e$e" bash -c '"$1/glad-train" pretrain --data "$2" --held-out "$3" --out "$4/pretrain" \
      --epochs "$5" --batch "$6" --seed "$7" --label-weight "$8" --resume &&
    cp "$4/pretrain/encoder.bpk" "$4/encoder-e$5.bpk" && cp "$4/pretrain/encoder.toml" "$4/encoder-e$5.toml"' \
    stage "$BIN" "$PRETRAIN_H5" "$SCORED_H5" "$RUN" "$e" "$BATCH" "$SEED" "$LABEL_WEIGHT"
done
stop_after pretrain

LAST=${EPOCHS##* }
for e in $EPOCHS; do
  step "features-e$e" "$BIN/glad-train" features --data "$SCORED_H5" --encoder "$RUN/encoder-e$e.bpk" \
    --out "$RUN/features-e$e.h5" --resume
done
stop_after features

# The last stage gets the whole curves (1/6 … 6/6); the earlier ones 6/6 only, for the budget table.
for e in $EPOCHS; do
  sixths=6
  [ "$e" = "$LAST" ] && sixths=1,2,3,4,5,6
  step "curves-e$e" "$BIN/glad-train" curves --features "$RUN/features-e$e.h5" --out "$RUN/curves-e$e" \
    --epochs "$HEAD_EPOCHS" --sixths "$sixths"
done
# The same heads without the merge direction, on the same features (6/6: what the direction adds).
step "curves-e$LAST-no-direction" "$BIN/glad-train" curves --features "$RUN/features-e$LAST.h5" \
  --out "$RUN/curves-e$LAST-no-direction" --epochs "$HEAD_EPOCHS" --no-direction --no-ceiling --sixths 6
stop_after curves

step "export-e$LAST" "$BIN/glad-train" export --features "$RUN/features-e$LAST.h5" --encoder "$RUN/encoder-e$LAST.bpk" \
  --out "$RUN/bundles" --epochs "$HEAD_EPOCHS"
stop_after export

python3 scripts/perception_summary.py "$RUN" "$EPOCHS" > "$RUN/summary.json.tmp"
mv "$RUN/summary.json.tmp" "$RUN/summary.json"
python3 scripts/perception_summary.py --table "$RUN" "$EPOCHS"
echo "summary: $RUN/summary.json · curves: $RUN/curves-e$LAST/f1-curves.png · bundles: $RUN/bundles"
