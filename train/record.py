"""Record one episode of a controller as a video (``.mp4``) or an animated image (``.gif``).

The frames are the env's ``rgb_array`` rendering (``quadcone_gym.render``), taken every ``100 / --fps`` control
steps, with an overlay: the time, the distance to the target, and which rotor motors have failed (red once a
fault has struck). The episode is flown as the evaluation protocol flies it (EVALUATION.md): reset seed
``--seed`` (default 1000, the protocol's first), deterministic actions, the policy's own observation
statistics. The env is the one recorded in the policy's ``training.json`` (QuadCone-v0 when there is none);
``--pattern`` and ``--condition`` (v1's named fault patterns and conditions, ``quadcone_gym.scenarios``),
``--mode`` and ``--env-kwargs`` go over it in that order.

Writing uses moviepy (as Gymnasium's ``RecordVideo`` does): ``pip install -e ".[train,video]"``.

Example::

    python train/record.py --model models/robust/model.zip --pattern all/mid --out docs/figures/robust_all_mid.gif
    python train/record.py --model models/rotor_loss/model.zip --out runs/rotor_loss.mp4
    python train/record.py --controller open_loop --mode rotor_loss --out runs/open_loop.mp4
"""

import sys

from quadcone_gym.evaluation.video import main

if __name__ == "__main__":
    sys.exit(main(doc=__doc__))
