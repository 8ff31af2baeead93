#!/usr/bin/python3
"""PyTorch twin of the whole MeshRet network (meshret/model.h) for bench/run_meshret_bench.sh.

    build/bench/bench_meshret --shapes PRESET > shapes.json
    /usr/bin/python3 bench/meshret_torch.py --shapes shapes.json [--batch B] [--repeats N] [--threads N]

The shapes (widths, layers, the six interaction groups' observation sensors K and pairs P, the
four geometry regions' sensors) come from the C++ network itself, so this reference follows the
network as it changes. The layers are the same: per group a per-sensor and a per-frame block
PointNet (nn/block_pointnet.h) with masked max-pools, four geometry block PointNets, the
motion MLP, with extra_inputs (paper) the end-effector velocity and root rotation MLPs added to
the DMI tokens, post-norm Transformer encoder and decoder (GELU or ReLU, dropout as configured)
with the alignment mask, the linear head. Inputs are random with the real shapes, masks all valid.

Passes, as bench_meshret --network times them: "forward" in eval mode under torch.no_grad();
"training step" in train mode: forward, the mean of the squared output, backward into every
parameter. Prints which BLAS PyTorch runs on, then one line per pass: "torch PASS ms", and
"torch peak_rss_mb N" (getrusage of this process). Asserts nothing. Without PyTorch it says how
to install it and exits with 3, which the runner reports as a skip.
"""

import argparse
import json
import re
import resource
import sys

try:
    import torch
    import torch.nn as tnn
except ImportError:
    print("meshret_torch.py: PyTorch is not installed; on Debian: sudo apt-get install python3-torch "
          "libopenblas0-openmp", file=sys.stderr)
    sys.exit(3)

from bench_nn_torch import median_seconds  # beside this script


def plain_norm(x):
    return torch.nn.functional.layer_norm(x, x.shape[-1:])


def masked_max(h, valid):
    """Max over the point axis -2 with a validity mask [.., P]; sets without a valid point give 0."""
    filled = h.masked_fill(~valid.unsqueeze(-1), torch.finfo(h.dtype).min)
    pooled = filled.amax(dim=-2)
    return torch.where(valid.any(dim=-1, keepdim=True), pooled, torch.zeros(()))


class BlockPointNet(tnn.Module):
    def __init__(self, width_in, widths, out):
        super().__init__()
        self.blocks = tnn.ModuleList()
        for k, w in enumerate(widths):
            last = k + 1 == len(widths)
            block = tnn.ModuleList([tnn.Linear(width_in, w), tnn.Linear(w, w), tnn.Linear(w, w)])
            if not last:
                block.append(tnn.Linear(2 * w, 2 * w))
            self.blocks.append(block)
            width_in = 2 * w
        self.out = tnn.Linear(widths[-1], out)

    def forward(self, x, valid):
        for block in self.blocks:
            local = torch.relu(block[0](x))
            g = masked_max(block[2](torch.relu(block[1](local))), valid)
            if len(block) == 3:
                x = torch.relu(plain_norm(g))
                break
            both = torch.cat([g.unsqueeze(-2).expand_as(local), local], dim=-1)
            x = torch.relu(plain_norm(both + block[3](both)))
        return self.out(x)


def norm_mlp(widths, dropout):
    """nn::NormMLP (torchvision.ops.MLP with LayerNorm): Linear, LayerNorm, ReLU, Dropout per
    hidden layer; the last Linear, Dropout."""
    layers = []
    for k in range(len(widths) - 1):
        layers.append(tnn.Linear(widths[k], widths[k + 1]))
        if k + 2 < len(widths):
            layers += [tnn.LayerNorm(widths[k + 1]), tnn.ReLU()]
        layers.append(tnn.Dropout(dropout))
    return tnn.Sequential(*layers)


def sinusoidal(length, d):
    pe = torch.zeros(length, d)
    pos = torch.arange(length, dtype=torch.float64).unsqueeze(1)
    i = torch.arange(0, d, 2, dtype=torch.float64)
    angle = pos / torch.pow(10000.0, i / d)
    pe[:, 0::2] = torch.sin(angle).float()
    pe[:, 1::2] = torch.cos(angle).float()
    return pe


class MeshRet(tnn.Module):
    def __init__(self, s):
        super().__init__()
        d, e = s["d_model"], s["bone_embedding"]
        self.s = s
        self.bone_embedding = tnn.Embedding(22, e)
        pair_width = s["pair_features"] + 2 * e + 4
        sensor_out = s["dmi_sensor_widths"][-1]
        self.per_sensor = tnn.ModuleList(
            [BlockPointNet(pair_width, s["dmi_sensor_widths"], sensor_out) for _ in s["groups"]])
        self.per_frame = tnn.ModuleList([BlockPointNet(sensor_out, s["dmi_frame_widths"], d) for _ in s["groups"]])
        self.dmi_proj = tnn.Linear(len(s["groups"]) * d, d)
        self.geometry = tnn.ModuleList(
            [BlockPointNet(s["geometry_features"] + e, s["geometry_widths"], d) for _ in s["regions"]])
        self.geometry_proj = tnn.Linear(len(s["regions"]) * d, d)
        self.motion = tnn.Sequential(tnn.Linear(22 * 6, d), tnn.ReLU(), tnn.Linear(d, d))
        kw = dict(d_model=d, nhead=s["heads"], dim_feedforward=s["ff"], dropout=s["dropout"],
                  activation=s["activation"], batch_first=True)
        self.encoder = tnn.TransformerEncoder(tnn.TransformerEncoderLayer(**kw), s["encoder_layers"],
                                              enable_nested_tensor=False)
        self.decoder = tnn.TransformerDecoder(tnn.TransformerDecoderLayer(**kw), s["decoder_layers"])
        self.head = tnn.Linear(d, 22 * 6)
        if s.get("extra_inputs"):
            self.ee_velocity = norm_mlp([s["end_effector_sensors"] * 3, d, d], s["dropout"])
            self.root_rotation = norm_mlp([6, d, d], s["dropout"])

    def geometry_token(self, features, bones):
        pooled = []
        for net, (f, b) in zip(self.geometry, zip(features, bones)):
            x = torch.cat([f, self.bone_embedding(b)], dim=-1)
            pooled.append(net(x, torch.ones(x.shape[:-1], dtype=torch.bool)))
        return self.geometry_proj(torch.cat(pooled, dim=-1)).unsqueeze(1)

    def forward(self, x):
        B, T = x["q"].shape[:2]
        d = self.s["d_model"]
        groups = []
        for g, (ps, pf) in enumerate(zip(self.per_sensor, self.per_frame)):
            feats = torch.cat([x["d"][g], self.bone_embedding(x["bi"][g]), self.bone_embedding(x["bj"][g]),
                               x["coords"][g]], dim=-1)
            per_sensor = ps(feats, x["valid"][g])
            groups.append(pf(per_sensor, x["valid"][g].any(dim=-1)))
        dmi = self.dmi_proj(torch.cat(groups, dim=-1)).reshape(B, T, d)
        if self.s.get("extra_inputs"):
            dmi = dmi + self.ee_velocity(x["ee"].flatten(-2)) + self.root_rotation(x["q"][:, :, 0])
        pe = sinusoidal(T + 1, d)
        enc_in = torch.cat([self.geometry_token(x["geo_target"], x["geo_bones"]), dmi], dim=1) + pe
        motion = self.motion(x["q"].reshape(B, T, 22 * 6))
        dec_in = torch.cat([self.geometry_token(x["geo_source"], x["geo_bones"]), motion], dim=1) + pe
        memory = self.encoder(enc_in)
        n = T + 1
        j = torch.arange(n)
        align = ~((j[None, :] < 1) | (j[None, :] == j[:, None]))
        out = self.decoder(dec_in, memory, memory_mask=align)
        return self.head(out[:, 1:]).reshape(B, T, 22, 6)


def inputs(s, B, gen):
    T = s["window"]
    N = B * T
    x = {"q": torch.randn(B, T, 22, 6, generator=gen), "d": [], "bi": [], "bj": [], "coords": [], "valid": []}
    for grp in s["groups"]:
        K, P = grp["K"], grp["P"]
        x["d"].append(torch.randn(N, K, P, s["pair_features"], generator=gen))
        x["bi"].append(torch.randint(0, 22, (N, K, P), generator=gen))
        x["bj"].append(torch.randint(0, 22, (N, K, P), generator=gen))
        x["coords"].append(torch.rand(N, K, P, 4, generator=gen))
        x["valid"].append(torch.ones(N, K, P, dtype=torch.bool))
    x["geo_source"] = [torch.randn(B, S, s["geometry_features"], generator=gen) for S in s["regions"]]
    x["geo_target"] = [torch.randn(B, S, s["geometry_features"], generator=gen) for S in s["regions"]]
    x["geo_bones"] = [torch.randint(0, 22, (B, S), generator=gen) for S in s["regions"]]
    x["ee"] = torch.randn(B, T, s["end_effector_sensors"], 3, generator=gen)
    return x


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shapes", required=True, help="the JSON of bench_meshret --shapes PRESET")
    parser.add_argument("--batch", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--check-parameters", action="store_true",
                        help="only build the twin and exit 0 if its parameter count is the C++ network's, 1 if not")
    args = parser.parse_args()
    with open(args.shapes) as f:
        s = json.load(f)

    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    torch.ones(64, 64) @ torch.ones(64, 64)  # binds the BLAS
    config = torch.__config__.show()
    blas = re.search(r"BLAS_INFO=([^,]*)", config)
    kernel = re.search(r"CPU capability usage: (\S+)", config)
    print("# torch %s, %d threads, BLAS_INFO=%s, CPU kernels %s" % (
        torch.__version__, torch.get_num_threads(), blas.group(1) if blas else "?",
        kernel.group(1) if kernel else "?"), flush=True)

    model = MeshRet(s)
    count = sum(p.numel() for p in model.parameters())
    if args.check_parameters:
        print("twin parameters %d, meshret %d" % (count, s["parameters"]))
        sys.exit(0 if count == s["parameters"] else 1)
    x = inputs(s, args.batch, torch.Generator().manual_seed(2))
    print("# torch parameters %d" % count, flush=True)

    model.eval()

    def infer():
        with torch.no_grad():
            model(x)

    print("torch forward_ms %.1f" % (median_seconds(args.repeats, infer) * 1e3), flush=True)
    model.train()

    def step():
        model.zero_grad(set_to_none=True)
        model(x).square().mean().backward()

    print("torch train_step_ms %.1f" % (median_seconds(args.repeats, step) * 1e3), flush=True)
    print("torch peak_rss_mb %.0f" % (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024), flush=True)


if __name__ == "__main__":
    main()
