"""The learned controllers and how they are trained, chosen and plotted.

* :mod:`.sb3_agent`: a trained Stable-Baselines3 model behind the agent interface;
* :mod:`.residual`: a policy that corrects a classical reference; :mod:`.clock_schedule`: a policy that
  sets how fast a classical reference runs;
* :mod:`.training`: ``train.py``'s training (hyperparameters in :data:`.training.HYPERPARAMS`);
* :mod:`.select_checkpoint`: a run's best checkpoint by benchmark, shipped as an agent;
* :mod:`.learning_curve`: a run's evaluation return over its training steps;
* :mod:`.distill`: ``mlp_distilled``, ``lqr_fast`` imitated by ``ppo_plain``'s network class.

Nothing is imported here: the policy modules are imported by the registry, and the training and
selection modules import the benchmark, which imports the registry (a package-level import of them
would loop back).
"""
