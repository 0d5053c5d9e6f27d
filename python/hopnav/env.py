"""HopEnv: a Gymnasium-style environment over hopnav's episode step (no Gymnasium needed)."""
import numpy as np

from . import _hopnav
from .spaces import Box, Dict, Discrete


class HopEnv:
    """One scenario of one body as an MDP, hop by hop.

    Observation: ``{"position": rest point on the surface [m, body frame] (3,), "facet": its facet,
    "features": phi(s), the scenario's features (or the policy file's) at it}``.
    Action: ``Discrete(headings x speeds)`` (a = heading + headings x speed index, the action grid of
    the sample files, or the policy file's), or with ``continuous=True`` a ``Box`` of
    (psi [deg] in [0, 360], speed [m/s] in [0, v_max]).
    Reward: the MDP's, -t/t_max per hop, +1 in a goal, -lambda in a hazard (1 by default), -1 for an
    escape. ``terminated``: goal, hazard or escape; ``truncated``: the scenario's horizon (or
    ``max_hops``). After an escape the observation stays at the last rest point.

    ``step()`` is the C++ episode step ``hopnav evaluate`` runs (``hopnav.Episode``):
    ``reset(seed=s, options={"episode": r})`` starts evaluate's episode r of seed s, and the same
    actions then fly the same hops. Without ``options``, successive resets run episodes 0, 1, 2, ...
    of the last seed given (1 before any).

    body: a ``Body`` or a body file; scenario: a ``Scenario`` or "FILE.toml:NAME"; policy: a policy
    file whose hop physics, action grid and features the environment then uses (so that its actions
    and ``policy_action`` match it); physics: the hop physics otherwise (see ``Simulator``).
    """

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, body, scenario, policy=None, features=None, continuous=False, physics=None, start_radius_m=0.0,
                 max_hops=10000, validation=False):
        self.body = body if isinstance(body, _hopnav.Body) else _hopnav.Body(str(body))
        self.scenario = scenario if isinstance(scenario, _hopnav.Scenario) else _hopnav.Scenario(str(scenario))
        if policy is not None:
            if physics is not None:
                raise _hopnav.InputError("physics: a policy file carries the hop physics it was trained on")
            trained = policy if isinstance(policy, _hopnav.PolicyFile) else _hopnav.PolicyFile(str(policy))
            self.simulator = _hopnav.Simulator(self.body, trained.hop_physics)
            self.grid = trained.grid
            spec = features or trained.features
        else:
            self.simulator = _hopnav.Simulator(self.body, physics)
            self.grid = _hopnav.default_action_grid(self.body, self.scenario.headings, self.scenario.speeds)
            spec = features or self.scenario.features
        self.feature_map = self.body.feature_map(spec, self.scenario)
        self.continuous = bool(continuous)
        self.start_radius_m = float(start_radius_m)
        self.max_hops = int(max_hops)
        self.validation = bool(validation)
        n = self.grid["headings"] * self.grid["speeds"]
        if self.continuous:
            self.action_space = Box(np.array([0.0, 0.0]), np.array([360.0, self.grid["v_max_m_s"]]))
        else:
            self.action_space = Discrete(n)
        reach = 4.0 * float(np.max(np.linalg.norm(self.body.vertices, axis=1)))
        self.observation_space = Dict({
            "position": Box(-reach, reach, (3,)),
            "facet": Discrete(len(self.body.faces)),
            "features": Box(-np.inf, np.inf, (len(self.feature_map),)),
        })
        self._seed = 1
        self._next_episode = 0
        self._episode = None
        self._last = None

    # Gymnasium API ---------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        options = dict(options or {})
        if seed is not None:
            self._seed = int(seed)
            self._next_episode = 0
            self.action_space.seed(seed)
            self.observation_space.seed(seed)
        r = int(options.pop("episode", self._next_episode))
        start_radius_m = float(options.pop("start_radius_m", self.start_radius_m))
        start = options.pop("start", None)
        if options:
            raise _hopnav.InputError("reset: unknown options " + ", ".join(sorted(options)) + " (episode, start_radius_m, start)")
        if r < 0:
            raise _hopnav.InputError("reset: the episode index must not be negative")
        self._next_episode = r + 1
        self._episode = _hopnav.Episode(self.simulator, self.scenario, seed=self._seed, episode=r, start_radius_m=start_radius_m,
                                        validation=self.validation, max_hops=self.max_hops, start=start)
        self._last = self._episode.rest
        return self._observation(self._last), {"seed": self._seed, "episode": r, "time_s": 0.0, "hops": 0}

    def step(self, action):
        if self._episode is None:
            raise _hopnav.Error("HopEnv.step: call reset() first")
        psi, speed, a = self._command(action)
        s = self._episode.step(psi, speed, a)
        rest = s["hop"]["rest"]
        if rest["facet"] >= 0:
            self._last = rest
        info = {"event": s["event"], "time_s": self._episode.time_s, "hops": self._episode.hops, "hop": s["hop"]}
        return self._observation(self._last), s["reward"], s["terminated"], s["truncated"], info

    def close(self):
        self._episode = None

    # hopnav additions --------------------------------------------------------------------------
    def policy_action(self, policy):
        """The action `policy` (a ``Policy`` from ``open_policy``) takes at the current state, drawn with the
        episode's own policy stream, exactly as ``hopnav evaluate`` does."""
        if self._episode is None:
            raise _hopnav.Error("HopEnv.policy_action: call reset() first")
        c = self._episode.act(policy)
        if self.continuous:
            return np.array([c.psi_deg, c.speed_m_s])
        if c.action < 0:
            raise _hopnav.InputError("policy_action: the " + policy.name + " policy gives continuous commands; make the env with continuous=True")
        return c.action

    @property
    def episode(self):
        """The underlying ``hopnav.Episode`` (time_s, hops, event, rest)."""
        return self._episode

    def _command(self, action):
        if self.continuous:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (2,) or not np.all(np.isfinite(a)) or a[1] < 0.0:
                raise _hopnav.InputError("step: a continuous action is (psi_deg, speed_m_s) with a finite heading and speed >= 0")
            return float(a[0]), float(a[1]), -1
        if not self.action_space.contains(action):
            raise _hopnav.InputError(f"step: action {action!r} is not in {self.action_space!r}")
        c = _hopnav.grid_command(self.grid, int(action))
        return c.psi_deg, c.speed_m_s, c.action

    def _observation(self, rest):
        p = np.asarray(rest["surface"], dtype=np.float64)
        return {"position": p, "facet": int(rest["facet"]), "features": self.feature_map.evaluate(p.reshape(1, 3))[0]}
