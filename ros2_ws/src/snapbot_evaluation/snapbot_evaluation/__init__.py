"""A run's gaits played in the simulation, in-process: the evaluator
(evaluate, its command evaluate_cli), renders (render_gait), learning curves
(plot_runs) and training without ROS (train_inproc, on sim_io)."""
