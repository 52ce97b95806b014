"""Export a trained PPO policy to ONNX, for inference without Python's training stack (on a flight computer, in
C++, in a browser).

The file computes the policy's deterministic action from a raw observation, with everything that sits between
them in the project folded in:

    action = clip(actor(clip((obs - mean) / sqrt(var + eps), -clip_obs, clip_obs)), -1, 1)

- ``obs``: input, float32, shape ``(batch, n_obs)``, the env's raw observation (35 entries on QuadCone-v0, 38 on
  QuadCone-v1; the layout is in the file's metadata and in ``help(quadcone_gym.QuadConeEnv)``);
- the VecNormalize observation statistics saved with the policy (``quadcone_gym.artifacts.stats_path``), unless
  ``--no-normalization``;
- ``actor``: the policy network and its action head (the mean of SB3's Gaussian, its deterministic action);
- ``action``: output, float32, shape ``(batch, 8)``, in [-1, 1]: what ``env.step`` takes. The env maps it to the
  eight motor rates (cone motors of arms 1-4, then rotor motors) and clips them into eq. 37's admissible
  region; ``docs/onnx.md`` gives the mapping for a vehicle's own firmware.

The exporter is torch's (``torch.onnx.export``); after writing the file, the script checks it with onnxruntime
against stable-baselines3's ``predict`` on observations of real episodes (the policy flying its own env from
protocol reset seeds) and prints the largest difference; above ``--tolerance`` (1e-5) it exits with 1.

Metadata (``onnx.ModelProto.metadata_props``): ``env_id``, ``env_kwargs`` (JSON), ``observation_layout``,
``action_layout`` and ``action_scaling`` (JSON: θ̇_max, ϖ_max, the control period; `motor_rates` maps an action
with them), ``source_model`` and ``source_statistics`` (file names with SHA-256),
``quadcone_gym_version``.

Needs the ``export`` extra (``pip install -e ".[export]"``: torch's exporter, onnx, onnxscript, onnxruntime).

Example::

    python train/export.py --model models/robust/model.zip --out runs/robust.onnx
    python train/export.py --model models/rotor_loss/model.zip --out runs/rotor_loss.onnx

The code is `quadcone_gym.training.export`.
"""

from __future__ import annotations

import sys

from quadcone_gym.training.export import main

if __name__ == "__main__":
    sys.exit(main())
