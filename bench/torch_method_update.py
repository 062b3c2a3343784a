#!/usr/bin/python3
"""PyTorch timing reference for one TD3, DAgger, BC+SAC, BC2SAC, ADV-Off, PPO or ADV-On update (docs/algorithms.md
§2.7-§2.13), the computation of `cosil-bench update --method td3|dagger|bc+sac|bc2sac|adv-off|ppo|adv-on`, on a padded
time-major batch of B whole episodes (vector observations).

Networks as docs/algorithms.md §3.1-§3.4: history [ReLU(Linear(|A|->8))(prev action), ReLU(Linear(obs->32))(o)]
-> LSTM(128) | GRU(128); actor [history, ReLU(Linear(obs->32))(o)] -> MLP [128, 128] -> |A| (TD3: tanh) or
2|A| (DAgger: mean, log-std); critic: own history, shortcut ReLU(Linear(obs+|A| -> 40)) on [o, a], two Q heads
MLP [128, 128] -> 1.
  td3     smoothed target action from the target actor, min of both target heads; critic Adam step; actor loss
          -min(Q1, Q2) through the updated critic; actor Adam step; Polyak of both targets (tau 0.005)
  dagger  <D(mu_t, pi_t)> over the valid slots: cross-entropy (discrete) or the squared distance on tanh(m);
          one actor Adam step; no critic
  bc+sac  SAC(-D): one actor pass, target with the target critic and -alpha log pi, critic Adam step, actor loss
          <(1 - w) l_RL + w d> through the updated critic (w = 0.5), actor Adam step, Polyak, alpha step
  bc2sac  the same in its BC phase (w = 1, alpha frozen); its SAC phase is bc+sac with w = 0
  adv-off bc+sac with w_t = exp(-20 d_aux,t) from an auxiliary imitation head (MLP [128, 128] on the actor's
          memory and shortcut), plus <d_aux>
  ppo     the B episodes as one rollout: old log-probabilities and values (no grad), GAE(0.95) with masks, normalised
          advantages; 4 epochs x 4 minibatches of whole episodes, each: actor and value network (own history, MLP ->
          1) forward, clipped surrogate + 0.5 clipped value loss - 0.01 entropy, clip_grad_norm_(0.5), two Adam steps
  adv-on  ppo with ADV-Off's auxiliary head and weights: <(1 - w)(l_clip - 0.01 H)> + <w d> + <d_aux>
PyTorch computes every padded step; masks restrict the losses to the valid ones.

  /usr/bin/python3 bench/torch_method_update.py --method td3 --case car-flag --threads 2 --json
OMP/OPENBLAS_NUM_THREADS are set from --threads before torch is imported.
"""
import argparse
import json
import os
import time

CASES = {  # obs dim, action dim, discrete, episode limit, gamma, lr
    "car-flag": (3, 1, False, 160, 0.9, 1e-3),
    "bumps-1d": (3, 4, True, 100, 0.9, 3e-4),
    "lunarlander-p": (5, 2, False, 160, 0.99, 3e-4),
}
ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("--method", choices=["td3", "dagger", "bc+sac", "bc2sac", "adv-off", "ppo", "adv-on"], default="td3")
ap.add_argument("--case", choices=sorted(CASES), default="car-flag")
ap.add_argument("--memory", choices=["lstm", "gru"], default="lstm")
ap.add_argument("--lengths", choices=["full", "mix"], default="full")
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--batch", type=int, default=32)
ap.add_argument("--warmup", type=int, default=3)
ap.add_argument("--iters", type=int, default=10)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--json", action="store_true")
args = ap.parse_args()
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[var] = str(args.threads)

import copy  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402

torch.set_num_threads(args.threads)
torch.manual_seed(args.seed)
OBS, A, DISCRETE, T, GAMMA, LR = CASES[args.case]
if args.method == "td3" and DISCRETE:
    raise SystemExit(f"--method td3: continuous actions only ({args.case} is discrete)")
B, H, M = args.batch, 128, 128


class History(nn.Module):
    def __init__(self):
        super().__init__()
        self.act, self.obs = nn.Linear(A, 8), nn.Linear(OBS, 32)
        self.rnn = (nn.LSTM if args.memory == "lstm" else nn.GRU)(40, H)

    def forward(self, pa, o):  # (T+1, B, .) -> (T+1, B, H)
        return self.rnn(torch.cat([torch.relu(self.act(pa)), torch.relu(self.obs(o))], -1))[0]


def mlp(i, o):
    return nn.Sequential(nn.Linear(i, M), nn.ReLU(), nn.Linear(M, M), nn.ReLU(), nn.Linear(M, o))


class Actor(nn.Module):
    def __init__(self, outputs):
        super().__init__()
        self.history, self.shortcut, self.head = History(), nn.Linear(OBS, 32), mlp(H + 32, outputs)

    def features(self, pa, o):  # the head's input [h_k, shortcut(o_k)]
        return torch.cat([self.history(pa, o), torch.relu(self.shortcut(o))], -1)

    def forward(self, pa, o):
        return self.head(self.features(pa, o))


class Critic(nn.Module):
    """continuous: shortcut on [o, a], heads -> 1; discrete: shortcut on o, heads -> |A|"""

    def __init__(self):
        super().__init__()
        self.history, self.shortcut = History(), nn.Linear(OBS + (0 if DISCRETE else A), 40)
        out = A if DISCRETE else 1
        self.q1, self.q2 = mlp(H + 40, out), mlp(H + 40, out)

    def forward(self, pa, o, a, slots=None):  # Q at the first `slots` slots (continuous: len(a)) for actions a
        n = slots if a is None else a.shape[0]
        h = self.history(pa, o)[:n]
        x = torch.cat([h, torch.relu(self.shortcut(o[:n] if a is None else torch.cat([o[:n], a], -1)))], -1)
        q1, q2 = self.q1(x), self.q2(x)
        return (q1, q2) if DISCRETE else (q1.squeeze(-1), q2.squeeze(-1))


rng = np.random.default_rng(args.seed)


def batch():
    lengths = np.full(B, T) if args.lengths == "full" else rng.integers(max(1, T // 4), T + 1, B)
    L = int(lengths.max())
    f = lambda *s: torch.tensor(rng.standard_normal(s), dtype=torch.float32)  # noqa: E731
    mask = torch.tensor((np.arange(L)[:, None] < lengths[None, :]).astype(np.float32))  # (L, B)
    if DISCRETE:
        a = torch.nn.functional.one_hot(torch.tensor(rng.integers(0, A, (L, B))), A).float()
        mu = torch.tensor(rng.integers(0, A, (L + 1, B)))
    else:
        a, mu = torch.tanh(f(L, B, A)), torch.tanh(f(L + 1, B, A))
    done = torch.zeros(L, B)
    pa = torch.cat([torch.zeros(1, B, A), a], 0)
    return dict(o=f(L + 1, B, OBS), pa=pa, a=a, r=f(L, B), d=done, mu=mu, mask=mask, n=mask.sum())


if args.method == "td3":
    actor, critic = Actor(A), Critic()
    actor_t, critic_t = Actor(A), Critic()
    actor_t.load_state_dict(actor.state_dict())
    critic_t.load_state_dict(critic.state_dict())
    opt_a, opt_c = torch.optim.Adam(actor.parameters(), lr=LR), torch.optim.Adam(critic.parameters(), lr=LR)

    def update(b):
        with torch.no_grad():
            nxt = torch.tanh(actor_t(b["pa"], b["o"]))[1:]
            nxt = torch.clamp(nxt + torch.clamp(0.2 * torch.randn_like(nxt), -0.5, 0.5), -1, 1)
            q1, q2 = critic_t(b["pa"][1:], b["o"][1:], nxt)  # the target critic's memory from slot 1, as before
            y = b["r"] + GAMMA * (1 - b["d"]) * torch.min(q1, q2)
        q1, q2 = critic(b["pa"], b["o"], b["a"])
        loss_q = ((((q1 - y) ** 2) + ((q2 - y) ** 2)) * b["mask"]).sum() / b["n"]
        opt_c.zero_grad()
        loss_q.backward()
        opt_c.step()
        critic.requires_grad_(False)
        a = torch.tanh(actor(b["pa"], b["o"]))[:-1]
        q1, q2 = critic(b["pa"], b["o"], a)
        loss_pi = (-torch.min(q1, q2) * b["mask"]).sum() / b["n"]
        opt_a.zero_grad()
        loss_pi.backward()
        opt_a.step()
        critic.requires_grad_(True)
        with torch.no_grad():
            for tgt, src in ((critic_t, critic), (actor_t, actor)):
                for tp, p in zip(tgt.parameters(), src.parameters()):
                    tp.mul_(1 - 0.005).add_(p, alpha=0.005)
elif args.method == "dagger":
    actor = Actor(A if DISCRETE else 2 * A)
    opt_a = torch.optim.Adam(actor.parameters(), lr=LR)

    def update(b):
        x = actor(b["pa"], b["o"])[:-1]
        if DISCRETE:
            logp = torch.log(torch.clamp(torch.softmax(x, -1), min=1e-8))
            d = -logp.gather(-1, b["mu"][:-1].unsqueeze(-1)).squeeze(-1)
        else:
            d = ((b["mu"][:-1] - torch.tanh(x[..., :A])) ** 2).mean(-1)
        loss = (d * b["mask"]).sum() / b["n"]
        opt_a.zero_grad()
        loss.backward()
        opt_a.step()

elif args.method in ("ppo", "adv-on"):
    actor, value = Actor(A if DISCRETE else 2 * A), Actor(1)
    aux = mlp(H + 32, A if DISCRETE else 2 * A) if args.method == "adv-on" else None
    actor_params = list(actor.parameters()) + (list(aux.parameters()) if aux is not None else [])
    params = actor_params + list(value.parameters())
    opt_a, opt_v = torch.optim.Adam(actor_params, lr=LR), torch.optim.Adam(value.parameters(), lr=LR)

    def policy(x, b, u):  # log pi(a_t) and H_t at the transition slots
        x = x[:-1]
        if DISCRETE:
            logp = torch.log_softmax(x, -1)
            return (logp * b["a"]).sum(-1), -(logp.exp() * logp).sum(-1)
        mean, ls = x[..., :A], torch.clamp(x[..., A:], -20, 2)
        lp = (-0.5 * ((u - mean) / ls.exp()) ** 2 - ls - 0.5 * math.log(2 * math.pi)).sum(-1)
        return lp, (ls + 0.5 + 0.5 * math.log(2 * math.pi)).sum(-1)

    def update(b):
        L = b["mask"].shape[0]
        u = None if DISCRETE else torch.atanh(torch.clamp(b["a"], -(1 - 1e-6), 1 - 1e-6))
        with torch.no_grad():
            v = value(b["pa"], b["o"])[..., 0]  # (L + 1, B)
            old_lp = policy(actor(b["pa"], b["o"]), b, u)[0]
            adv, nxt = torch.zeros(L, B), torch.zeros(B)
            for t in reversed(range(L)):  # padded steps get 0, so nothing flows back past an episode's end
                live = 1 - b["d"][t]
                delta = b["r"][t] + GAMMA * live * v[t + 1] - v[t]
                nxt = (delta + GAMMA * 0.95 * live * nxt) * b["mask"][t]
                adv[t] = nxt
            ret = adv + v[:-1]
            valid = b["mask"] > 0
            mean, std = adv[valid].mean(), adv[valid].std()
            adv = (adv - mean) / (std + 1e-5)
        for epoch in range(4):
            order = torch.randperm(B)
            for mb in order.chunk(4):
                m = b["mask"][:, mb]
                n = m.sum()
                sub = {k: b[k][:, mb] for k in ("pa", "o", "a", "mu")}
                f = actor.features(sub["pa"], sub["o"])
                x = actor.head(f)
                lp, ent = policy(x, sub, None if DISCRETE else u[:, mb])
                ratio = torch.exp(lp - old_lp[:, mb])
                a_ = adv[:, mb]
                clip_terms = -torch.min(ratio * a_, torch.clamp(ratio, 0.8, 1.2) * a_)
                vv = value(sub["pa"], sub["o"])[:-1, :, 0]
                v_old = v[:-1, mb]
                v_clip = v_old + (vv - v_old).clamp(-0.2, 0.2)
                r_ = ret[:, mb]
                value_loss = 0.5 * (torch.max((vv - r_) ** 2, (v_clip - r_) ** 2) * m).sum() / n
                if aux is not None:
                    side = aux(f)[:-1]
                    if DISCRETE:
                        d_of = lambda z: -torch.log(torch.clamp(torch.softmax(z, -1), min=1e-8)).gather(-1, sub["mu"][:-1].unsqueeze(-1)).squeeze(-1)  # noqa: E731,E501
                    else:
                        d_of = lambda z: ((sub["mu"][:-1] - torch.tanh(z[..., :A])) ** 2).mean(-1)  # noqa: E731
                    d, d_aux = d_of(x[:-1]), d_of(side)
                    w = torch.exp(-20.0 * d_aux.detach())
                    loss = (((1 - w) * (clip_terms - 0.01 * ent) + w * d + d_aux) * m).sum() / n + 0.5 * value_loss
                else:
                    loss = ((clip_terms - 0.01 * ent) * m).sum() / n + 0.5 * value_loss
                opt_a.zero_grad()
                opt_v.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(params, 0.5)
                opt_a.step()
                opt_v.step()

else:  # the hybrids on SAC(-D)
    actor = Actor(A if DISCRETE else 2 * A)
    aux = mlp(H + 32, A if DISCRETE else 2 * A) if args.method == "adv-off" else None
    critic = Critic()
    critic_t = copy.deepcopy(critic).requires_grad_(False)
    log_alpha = torch.zeros(1, requires_grad=True)
    opt_a = torch.optim.Adam(list(actor.parameters()) + (list(aux.parameters()) if aux is not None else []), lr=LR)
    opt_c, opt_l = torch.optim.Adam(critic.parameters(), lr=LR), torch.optim.Adam([log_alpha], lr=LR)
    H_BAR = (0.0 if args.method == "adv-off" else 0.7) * math.log(A) if DISCRETE else -float(A)
    alpha = [1.0]

    def head(x, mu):  # the policy at every slot: R = log pi (SAC's regulariser), d = D(mu, pi), samples
        if DISCRETE:
            prob = torch.softmax(x, -1)
            logp = torch.log(torch.clamp(prob, min=1e-8))
            return dict(prob=prob, reg=(prob * logp).sum(-1), d=-logp.gather(-1, mu.unsqueeze(-1)).squeeze(-1))
        mean, log_std = x[..., :A], torch.clamp(x[..., A:], -20, 2)
        std = torch.exp(log_std)
        u = mean + std * torch.randn_like(mean)
        act = torch.tanh(u)
        logp = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi) - torch.log(1 - act * act + 1e-6)).sum(-1)
        return dict(act=act, reg=logp, d=((mu - torch.tanh(mean)) ** 2).mean(-1))

    def expected_min_q(pi, q1, q2, rows):
        q = torch.min(q1, q2)
        return (pi["prob"][rows] * q).sum(-1) if DISCRETE else q

    def update(b):
        L = b["mask"].shape[0]
        now, nxt = slice(0, L), slice(1, L + 1)
        feats = actor.features(b["pa"], b["o"])
        pi = head(actor.head(feats), b["mu"])
        with torch.no_grad():
            q1, q2 = critic_t(b["pa"][1:], b["o"][1:], None if DISCRETE else pi["act"][nxt], slots=L)
            y = b["r"] + GAMMA * (1 - b["d"]) * (expected_min_q(pi, q1, q2, nxt) - alpha[0] * pi["reg"][nxt])
        q1, q2 = critic(b["pa"], b["o"], None if DISCRETE else b["a"], slots=L)
        if DISCRETE:
            idx = b["a"].argmax(-1, keepdim=True)
            q1, q2 = q1.gather(-1, idx).squeeze(-1), q2.gather(-1, idx).squeeze(-1)
        loss_q = ((((q1 - y) ** 2) + ((q2 - y) ** 2)) * b["mask"]).sum() / b["n"]
        opt_c.zero_grad()
        loss_q.backward()
        opt_c.step()
        critic.requires_grad_(False)
        q1, q2 = critic(b["pa"], b["o"], None if DISCRETE else pi["act"][now], slots=L)
        l_rl = alpha[0] * pi["reg"][now] - expected_min_q(pi, q1, q2, now)
        extra = 0
        if args.method == "adv-off":
            d_aux = head(aux(feats), b["mu"])["d"][now]
            w, extra = torch.exp(-20.0 * d_aux.detach()), d_aux
        else:
            w = 0.5 if args.method == "bc+sac" else 1.0
        loss_pi = (((1 - w) * l_rl + w * pi["d"][now] + extra) * b["mask"]).sum() / b["n"]
        opt_a.zero_grad()
        loss_pi.backward()
        opt_a.step()
        critic.requires_grad_(True)
        with torch.no_grad():
            for tp, p in zip(critic_t.parameters(), critic.parameters()):
                tp.mul_(1 - 0.005).add_(p, alpha=0.005)
        if args.method != "bc2sac":  # BC2SAC's alpha is frozen in its BC phase
            stat = (pi["reg"][now].detach() * b["mask"]).sum() / b["n"]
            opt_l.zero_grad()
            (log_alpha.exp() * (-stat - H_BAR)).backward()
            opt_l.step()
            alpha[0] = log_alpha.exp().item()

batches = [batch() for _ in range(args.warmup + args.iters)]
for b in batches[: args.warmup]:
    update(b)
times = []
for b in batches[args.warmup:]:
    t0 = time.perf_counter()
    update(b)
    times.append(time.perf_counter() - t0)
result = dict(bench="torch_update", method=args.method, case=args.case, memory=args.memory, lengths=args.lengths,
              threads=args.threads, B=B, T=T, ms_per_update_median=1e3 * float(np.median(times)),
              ms_per_update_min=1e3 * min(times), torch=torch.__version__)
print(json.dumps(result) if args.json else f"{args.method} {args.case}: {result['ms_per_update_median']:.1f} ms per update")
