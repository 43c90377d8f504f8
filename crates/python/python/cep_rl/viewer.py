"""Recording any cep_rl env for the rerun viewer (``pip install "cep_rl[rerun]"``: rerun-sdk
0.36.3, the version ``train --features viewer`` writes).

``RerunRecorder(env, "episode.rrd")`` wraps an env made by ``gymnasium.make("cep_rl/...")`` or
``cep_rl.CepRlEnv`` (composer wrappers included) and logs every reset and step: the env's bodies
in 3-D (the Rust env's ``bodies()``: PuckHit's table, rims, target, puck, mallet and iiwa links;
KukaReach's link capsules, obstacles and target), and beside them the reward and its terms, each
action entry and the info's collision flag and distance, on the ``step`` timeline (control steps
since the recording began) and ``time`` (seconds, at the env's control period ``dt``, else at its
``metadata["render_fps"]``). Open the file with ``rerun episode.rrd``.
"""

from typing import Any

import gymnasium
import numpy as np

__all__ = ["RerunRecorder"]


def _rerun():
    try:
        import rerun
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError(
            'RerunRecorder needs rerun-sdk 0.36.3: pip install "cep_rl[rerun]"'
            ' (or pip install rerun-sdk==0.36.3)'
        ) from e
    return rerun


def _control_period(env: gymnasium.Env) -> float:
    """The env's control period in seconds: its ``dt`` (a cep_rl env's, from its spec, or any
    env's that has one), else ``1 / metadata["render_fps"]``, else 1/30."""
    dt = getattr(env.unwrapped, "dt", None)
    if dt:
        return float(dt)
    return 1.0 / float(env.metadata.get("render_fps") or 30)


def _shape(rr, body: dict[str, Any]):
    """The rerun archetype of one of ``bodies()``'s shapes, in the body's frame."""
    kind = body["shape"]
    if kind == "capsule":
        length = body["length"]
        # rerun's capsule runs from its origin along +z; ours is centred.
        return rr.Capsules3D(
            lengths=[length], radii=[body["radius"]], translations=[[0.0, 0.0, -0.5 * length]]
        )
    if kind == "cylinder":
        return rr.Cylinders3D(lengths=[body["length"]], radii=[body["radius"]])
    if kind == "cuboid":
        return rr.Boxes3D(half_sizes=[body["half_extents"]], fill_mode="solid")
    if kind == "sphere":
        r = body["radius"]
        return rr.Ellipsoids3D(half_sizes=[[r, r, r]], fill_mode="solid")
    raise ValueError(f"body {body['name']!r}: unknown shape {kind!r}")


class RerunRecorder(gymnasium.Wrapper):
    """Logs ``env``'s episodes to a rerun recording (see the module docs).

    ``path``: the .rrd file to write; or ``recording``: a ``rerun.RecordingStream`` of your own
    (one that spawns a viewer or connects to one). ``close()`` flushes the recording.
    """

    def __init__(self, env, path=None, *, recording=None, name: str | None = None):
        super().__init__(env)
        rr = _rerun()
        if (path is None) == (recording is None):
            raise ValueError("give RerunRecorder a path to save to, or a recording, not both")
        self._rr = rr
        if recording is None:
            recording = rr.RecordingStream("cep_rl", recording_id=None)
            recording.save(str(path))
        self.recording = recording
        if name is not None:
            rr.send_recording_name(name, recording=recording)
        self._step = 0
        self._episode = -1
        self._shapes_logged: set[str] = set()
        self._dt = _control_period(env)
        recording.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        import rerun.blueprint as rrb

        recording.send_blueprint(
            rrb.Blueprint(
                rrb.Horizontal(
                    rrb.Spatial3DView(name="scene", origin="/world"),
                    rrb.Vertical(
                        rrb.TimeSeriesView(name="reward and its terms", origin="/signals/reward"),
                        rrb.TimeSeriesView(name="action", origin="/signals/action"),
                        rrb.TimeSeriesView(name="collision, distance", contents=[
                            "/signals/collision", "/signals/distance"
                        ]),
                    ),
                    column_shares=[3, 2],
                ),
                collapse_panels=True,
            )
        )

    def _at(self):
        self.recording.set_time("step", sequence=self._step)
        self.recording.set_time("time", duration=self._step * self._dt)

    def _bodies(self):
        rr, rec = self._rr, self.recording
        for body in self.env.unwrapped.bodies():
            entity = f"world/{body['name']}"
            if entity not in self._shapes_logged:
                rec.log(f"{entity}/shape", _shape(rr, body), static=True)
                self._shapes_logged.add(entity)
            transform = rr.Transform3D(
                translation=body["position"], quaternion=rr.Quaternion(xyzw=body["rotation"])
            )
            # A body that stays is logged once per episode (a target moves between episodes).
            if body["moves"] or self._fresh:
                rec.log(entity, transform)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        if self._episode >= 0:
            self._step += 1
        self._episode += 1
        self._fresh = True
        self._at()
        self.recording.log("log", self._rr.TextLog(f"episode {self._episode}"))
        self._bodies()
        self._fresh = False
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        rr, rec = self._rr, self.recording
        self._step += 1
        self._at()
        self._bodies()
        rec.log("signals/reward/total", rr.Scalars(float(reward)))
        for term, value in (info.get("reward_terms") or {}).items():
            rec.log(f"signals/reward/{term}", rr.Scalars(float(value)))
        for i, a in enumerate(np.asarray(action, dtype=np.float64).ravel()):
            rec.log(f"signals/action/{i}", rr.Scalars(float(a)))
        if info.get("collision") is not None:
            rec.log("signals/collision", rr.Scalars(float(bool(info["collision"]))))
        if info.get("distance") is not None:
            rec.log("signals/distance", rr.Scalars(float(info["distance"])))
        return obs, reward, terminated, truncated, info

    def close(self):
        self.recording.flush()
        super().close()
