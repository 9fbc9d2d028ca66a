"""The pipeline around the hunters: training runs (`training`, `train_callbacks`, `hyperparams`, `vec_env`),
evaluation reports (`evaluation`, `evaluate_servo`), statistics across seeds (`stats`) and sweeps on Ray Tune
(`sweep_spec`, `sweep`, `sweep_report`). `train.py` and `evaluate.py` are its command lines."""
