"""The learned controllers and how they are trained, chosen and plotted.

* :mod:`.sb3_agent`: a trained Stable-Baselines3 model behind the agent interface;
* :mod:`.residual`: a policy that corrects a classical reference; :mod:`.clock_schedule`: a policy that
  sets how fast a classical reference runs;
* :mod:`.training`: ``train.py``'s command line and steps, over :mod:`.run_config` (what a run is:
  the hyperparameter block, :data:`.run_config.HYPERPARAMS`), :mod:`.run_blocks` (the block's
  wrappers and callbacks), :mod:`.run_build` (its environments, model and callbacks) and
  :mod:`.run_folder` (its files);
* :mod:`.select_checkpoint`: a run's best checkpoint by benchmark, shipped as an agent;
* :mod:`.learning_curve`: a run's evaluation return over its training steps;
* :mod:`.distill`: ``mlp_distilled``, ``lqr_fast`` imitated by an SB3 MLP policy.

Nothing is imported here: the policy modules are imported by the registry, and the training and
selection modules import the benchmark, which imports the registry (a package-level import of them
would loop back).
"""
