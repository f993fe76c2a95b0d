#!/usr/bin/python3
"""A straightforward PyTorch CPU reference of NGP distribution matching (docs/method.md §4-5), same
configuration as bench/learn/ngp_bench.cpp: hash grid (L levels x 2 features, 2^log2_table
entries, base 16, scale 1.3, dense coarse levels, xor-prime hash), 2x64 ReLU MLP without biases,
sigmoid heads, Laplace mixture reference from K transformed candidates (softmax weights, lower
median), cancellation-free Laplace KL, stop-gradient label loss, identity regulariser, one Adam
over network + transforms + logits. Autograd does the backward.

Prints `rays_per_second: X` (wall) and `rays_per_cpu_second: Y` (process CPU time; steadier on a
shared machine), over the steps after one warm-up step. Run under /usr/bin/python3
(Debian's python3-torch):  /usr/bin/python3 bench/learn/torch_reference.py --threads 2
"""
import argparse
import math
import time

import torch

PRIMES = (1, 2654435761, 805459861)


class HashGrid(torch.nn.Module):
    def __init__(self, levels, log2_table, base=16, scale=1.3):
        super().__init__()
        T = 1 << log2_table
        self.T = T
        self.scales, self.res, self.dense = [], [], []
        tables = []
        for l in range(levels):
            s = base * scale ** l
            r = int(math.floor(s)) + 2
            dense = r ** 3 <= T
            n = r ** 3 if dense else T
            self.scales.append(s)
            self.res.append(r)
            self.dense.append(dense)
            tables.append(torch.nn.Parameter((torch.rand(n, 2) * 2 - 1) * 1e-4))
        self.tables = torch.nn.ParameterList(tables)

    def forward(self, x):  # x [N, 3] in [0, 1]
        feats = []
        for l, table in enumerate(self.tables):
            pos = x * self.scales[l]
            cell = torch.floor(pos)
            frac = pos - cell
            cell = cell.long()
            out = 0
            for c in range(8):
                d = torch.tensor([c & 1, (c >> 1) & 1, (c >> 2) & 1])
                v = cell + d
                w = torch.prod(torch.where(d.bool(), frac, 1 - frac), dim=1, keepdim=True)
                if self.dense[l]:
                    r = self.res[l]
                    idx = v[:, 0] + r * (v[:, 1] + r * v[:, 2])
                else:
                    idx = (v[:, 0] * PRIMES[0]) ^ (v[:, 1] * PRIMES[1]) ^ (v[:, 2] * PRIMES[2])
                    idx = idx & (self.T - 1)
                out = out + w * table[idx]
            feats.append(out)
        return torch.cat(feats, dim=1)


def kl_laplace(mu_p, b_p, mu_q, b_q):
    d = (mu_p - mu_q).abs()
    r = b_p / b_q
    return ((r - 1) - torch.log1p(r - 1)) + (d / b_q + r * torch.expm1(-d / b_p))


def lower_median(x, dim):
    return torch.median(x, dim=dim).values  # torch.median returns the lower middle


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, default=32)
    ap.add_argument("--log2_table", type=int, default=19)
    ap.add_argument("--batch", type=int, default=65536)
    ap.add_argument("--K", type=int, default=16)
    ap.add_argument("--segments", type=int, default=256)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    S, K, B = a.segments, a.K, a.batch

    grid = HashGrid(a.levels, a.log2_table)
    mlp = torch.nn.Sequential(torch.nn.Linear(2 * a.levels, 64, bias=False), torch.nn.ReLU(),
                              torch.nn.Linear(64, 64, bias=False), torch.nn.ReLU(),
                              torch.nn.Linear(64, 10, bias=False))
    eye = torch.eye(3, 4)
    T_a = torch.nn.Parameter(eye.repeat(S, K, 1, 1).clone())
    T_r = torch.nn.Parameter(torch.tensor([1.0, 0.0]).repeat(S, K, 1).clone())
    T_m = torch.nn.Parameter(torch.tensor([1.0, 0.0]).repeat(S, K, 1).clone())
    z = torch.nn.Parameter(torch.zeros(S, K, 3))
    opt = torch.optim.Adam(list(grid.parameters()) + list(mlp.parameters()) + [T_a, T_r, T_m, z], lr=1e-2)

    # Synthetic batch data: surface points on the faces of a box, K candidates per ray (uint8 like
    # the real ones), segment ids.
    def batch():
        p = torch.rand(B, 3) * 0.8 + 0.1
        face = torch.randint(0, 3, (B,))
        p[torch.arange(B), face] = torch.where(torch.rand(B) < 0.5, 0.1, 0.9)
        cand = torch.randint(0, 256, (B, K, 5), dtype=torch.uint8).float() / 255.0
        seg = torch.randint(0, S, (B,))
        return p, cand, seg

    tau_logit = tau_err = 1.0
    times, cpu = [], []
    for step in range(a.steps + 1):
        p, cand, seg = batch()
        t0 = time.perf_counter()
        c0 = time.process_time()
        opt.zero_grad(set_to_none=False)
        raw = torch.sigmoid(mlp(grid(p)))
        mu_q = torch.cat([raw[:, 0:3], 0.02 + 0.98 * raw[:, 6:7], raw[:, 8:9]], dim=1)
        bq = torch.cat([raw[:, 3:6], raw[:, 7:8], raw[:, 9:10]], dim=1)
        b_q = bq + (bq.clamp(min=0.01) - bq).detach()  # straight-through floor, as ours
        A = T_a[seg]  # [B, K, 3, 4]
        alb = (torch.einsum("bkij,bkj->bki", A[..., :3], cand[..., :3]) + A[..., 3]).clamp(0, 1)
        tr, tm = T_r[seg], T_m[seg]
        rough = (tr[..., 0] * cand[..., 3] + tr[..., 1]).clamp(0.02, 1)
        metal = (tm[..., 0] * cand[..., 4] + tm[..., 1]).clamp(0, 1)
        xbar = torch.cat([alb, rough[..., None], metal[..., None]], dim=2)  # [B, K, 5]
        logits = z[seg]  # [B, K, 3]
        w = torch.softmax(logits / tau_logit, dim=1)
        w5 = torch.cat([w[..., 0:1].expand(-1, -1, 3), w[..., 1:3]], dim=2)
        mu_p = (w5 * xbar).sum(1)
        b_p = lower_median((xbar - mu_p[:, None, :]).abs(), dim=1).clamp(min=0.01)
        l_data = kl_laplace(mu_p, b_p, mu_q, b_q).mean()
        err = (mu_q.detach()[:, None, :] - xbar.detach()).abs()
        e = torch.stack([err[..., 0:3].mean(-1), err[..., 3], err[..., 4]], dim=2)
        q = torch.softmax(-e / tau_err, dim=1)
        l_label = -(q * torch.log_softmax(logits / tau_logit, dim=1)).sum(1).mean()
        Aa = A[..., :3]
        I = torch.eye(3)
        R_a = ((Aa - I) ** 2).sum((-1, -2)) + (A[..., 3] ** 2).sum(-1) + \
              ((Aa @ Aa.transpose(-1, -2) - I) ** 2).sum((-1, -2))
        R_r = (tr[..., 0] - 1) ** 2 + tr[..., 1] ** 2
        R_m = (tm[..., 0] - 1) ** 2 + tm[..., 1] ** 2
        reg = (R_a + R_r + R_m).mean()
        loss = l_data + l_label + 100.0 * reg
        loss.backward()
        opt.step()
        dt = time.perf_counter() - t0
        dc = time.process_time() - c0
        if step > 0:
            times.append(dt)
            cpu.append(dc)
    rps = B * len(times) / sum(times)
    print(f"loss: {loss.item():.6f}")
    print(f"rays_per_second: {rps:.1f}")
    print(f"rays_per_cpu_second: {B * len(cpu) / sum(cpu):.1f}")


if __name__ == "__main__":
    main()
