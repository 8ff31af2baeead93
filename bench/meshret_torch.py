#!/usr/bin/python3
"""PyTorch twin of the whole MeshRet network (meshret/model.h) for bench/run_meshret_bench.sh.

    build/bench/bench_meshret --shapes PRESET > shapes.json
    /usr/bin/python3 bench/meshret_torch.py --shapes shapes.json [--batch B] [--repeats N] [--threads N]
    build/bench/bench_meshret --parity tiny DIR && /usr/bin/python3 bench/meshret_torch.py --parity DIR

The shapes (widths, layers, the six interaction groups' observation sensors K and pairs P, the
four geometry regions' sensors, the head) come from the C++ network itself, so this reference
follows the network as it changes. The layers are the same: per group a per-sensor and a
per-frame block PointNet (nn/block_pointnet.h) with masked max-pools, four geometry block
PointNets with masked max-pools, the motion MLP over the rotations with the root made relative
to the window's first frame, with extra_inputs (paper) the end-effector velocity and root
rotation MLPs added to the DMI tokens, post-norm Transformer encoder and decoder (GELU or ReLU,
dropout as configured) with the alignment mask, the linear head ("residual": added to the source
rotations), the source's root rotation copied. With as_released (paper) the released code's
cross-attention mask, positional-encoding dropout, sensor coordinates, per-part embeddings and
PointNet norm, as the C++ network (meshret/model_config.h). Inputs are random with the real shapes, masks all
valid.

Passes, as bench_meshret --network times them: "forward" in eval mode under torch.no_grad();
"training step" in train mode: forward, the mean of the squared output, backward into every
parameter. Prints which BLAS PyTorch runs on, then one line per pass: "torch PASS ms", and
"torch peak_rss_mb N" (getrusage of this process). Asserts nothing. Without PyTorch it says how
to install it and exits with 3, which the runner reports as a skip.

--parity DIR checks that the twin is the C++ network: it loads the weights bench_meshret --parity
wrote into the twin by name (twin_name), gathers the twin's inputs from the C++ forward's, runs
in float64 and compares the outputs, the loss and every parameter's gradient (parity); prints
one line per tensor and exits 1 on any disagreement. bench/check_torch_twin.sh (a ctest) runs it.
"""

import argparse
import json
import math
import os
import re
import resource
import sys

try:
    import numpy  # a dependency of Debian's python3-torch
    import torch
    import torch.nn as tnn
except ImportError:
    print("meshret_torch.py: PyTorch is not installed; on Debian: sudo apt-get install python3-torch "
          "libopenblas0-openmp", file=sys.stderr)
    sys.exit(3)

from bench_nn_torch import median_seconds  # beside this script


def plain_norm(x, unbiased=False):
    """The PointNets' parameter-free norm: LayerNorm's, or with `unbiased` the released code's own
    (model/pointnet.py), (x - mean) / sqrt(var + 1e-5) with torch's var() over D - 1. Written as the
    released code writes it, that norm is five elementwise passes, which doubled this twin's `paper`
    forward; the same function through LayerNorm's fused kernel is
    sqrt((D - 1) / D) * layer_norm(x, eps = 1e-5 (D - 1) / D), as a competent user would write it."""
    if not unbiased:
        return torch.nn.functional.layer_norm(x, x.shape[-1:])
    D = x.shape[-1]
    return torch.nn.functional.layer_norm(x, x.shape[-1:], eps=1e-5 * (D - 1) / D) * math.sqrt((D - 1) / D)


def masked_max(h, valid):
    """Max over the point axis -2 with a validity mask [.., P]; sets without a valid point give 0."""
    filled = h.masked_fill(~valid.unsqueeze(-1), torch.finfo(h.dtype).min)
    pooled = filled.amax(dim=-2)
    return torch.where(valid.any(dim=-1, keepdim=True), pooled, pooled.new_zeros(()))


class BlockPointNet(tnn.Module):
    def __init__(self, width_in, widths, out, unbiased=False):
        super().__init__()
        self.unbiased = unbiased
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
                x = torch.relu(plain_norm(g, self.unbiased))
                break
            both = torch.cat([g.unsqueeze(-2).expand_as(local), local], dim=-1)
            x = torch.relu(plain_norm(both + block[3](both), self.unbiased))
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


def sinusoidal(length, d, dtype):
    """nn::sinusoidal_encoding: computed in float64, then rounded to the network's type."""
    pe = torch.zeros(length, d, dtype=dtype)
    pos = torch.arange(length, dtype=torch.float64).unsqueeze(1)
    i = torch.arange(0, d, 2, dtype=torch.float64)
    angle = pos / torch.pow(10000.0, i / d)
    pe[:, 0::2] = torch.sin(angle).to(dtype)
    pe[:, 1::2] = torch.cos(angle).to(dtype)
    return pe


def relative_root(q):
    """meshret::with_relative_root: Q [B, T, 22, 6] with each window's root rotation made relative to
    its first frame's, R_0^T R_t; R_0 is the Gram-Schmidt of the first frame's two 6-D columns and
    R_0^T is applied to both columns of every frame's root. Data: no gradient flows through it."""
    q = q.detach().clone()
    first = q[:, 0, 0].to(torch.float64)  # [B, 6], in double as the C++
    b1 = first[:, :3] / first[:, :3].norm(dim=-1, keepdim=True)
    a2 = first[:, 3:]
    b2 = a2 - (b1 * a2).sum(dim=-1, keepdim=True) * b1
    b2 = b2 / b2.norm(dim=-1, keepdim=True)
    r0 = torch.stack([b1, b2, torch.cross(b1, b2, dim=-1)], dim=-1)  # [B, 3, 3], columns b1 b2 b3
    columns = q[:, :, 0].to(torch.float64).reshape(q.shape[0], q.shape[1], 2, 3)  # [B, T, 2, 3]
    q[:, :, 0] = torch.einsum("bki,btck->btci", r0, columns).reshape(q.shape[0], q.shape[1], 6).to(q.dtype)
    return q


class MeshRet(tnn.Module):
    def __init__(self, s):
        super().__init__()
        d, e = s["d_model"], s["bone_embedding"]
        self.s = s
        released = s["as_released"]
        self.bone_embedding = tnn.Embedding(s["embedding_rows"], e)  # per bone, or as released per body part
        pair_width = s["pair_features"] + 2 * e + 2 * s["sensor_coordinates"]
        sensor_out = s["dmi_sensor_widths"][-1]
        self.per_sensor = tnn.ModuleList(
            [BlockPointNet(pair_width, s["dmi_sensor_widths"], sensor_out, released) for _ in s["groups"]])
        self.per_frame = tnn.ModuleList(
            [BlockPointNet(sensor_out, s["dmi_frame_widths"], d, released) for _ in s["groups"]])
        self.dmi_proj = tnn.Linear(len(s["groups"]) * d, d)
        geometry_width = s["place_features"] + s["sensor_coordinates"] + e
        self.geometry = tnn.ModuleList(
            [BlockPointNet(geometry_width, s["geometry_widths"], d, released) for _ in s["regions"]])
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
        # As released: dropout after the positional encoding, one module for both sequences.
        self.position_dropout = tnn.Dropout(s["dropout"]) if released else tnn.Identity()

    def geometry_token(self, features, rows, valid, coords):
        """features [B, S_r, 14] per region; as released their place features (the first 12) are
        followed by the sensors' own coordinates (t, cos phi, sin phi) instead of (l, phi / 2 pi)."""
        pooled = []
        for net, f, r, v, c in zip(self.geometry, features, rows, valid, coords):
            if self.s["as_released"]:
                f = torch.cat([f[..., :self.s["place_features"]], c], dim=-1)
            pooled.append(net(torch.cat([f, self.bone_embedding(r)], dim=-1), v))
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
        q_relative = relative_root(x["q"])
        if self.s.get("extra_inputs"):
            dmi = dmi + self.ee_velocity(x["ee"].flatten(-2)) + self.root_rotation(q_relative[:, :, 0])
        pe = sinusoidal(T + 1, d, dmi.dtype)
        target = self.geometry_token(x["geo_target"], x["geo_bones"], x["geo_valid_target"], x["geo_coords"])
        enc_in = self.position_dropout(torch.cat([target, dmi], dim=1) + pe)
        motion = self.motion(q_relative.reshape(B, T, 22 * 6))
        source = self.geometry_token(x["geo_source"], x["geo_bones"], x["geo_valid_source"], x["geo_coords"])
        dec_in = self.position_dropout(torch.cat([source, motion], dim=1) + pe)
        memory = self.encoder(enc_in)
        n = T + 1
        query, key = torch.arange(n)[:, None], torch.arange(n)[None, :]
        if self.s["as_released"]:  # query 0 sees every memory token, query t only token t
            align = ~((query == 0) | (key == query))
        else:  # every query sees token 0 and its own
            align = ~((key < 1) | (key == query))
        out = self.decoder(dec_in, memory, memory_mask=align)
        q = self.head(out[:, 1:]).reshape(B, T, 22, 6)
        if self.s["head"] == "residual":
            q = x["q"] + q
        return torch.cat([x["q"][:, :, :1], q[:, :, 1:]], dim=2)  # the source's root, never predicted


def inputs(s, B, gen):
    T = s["window"]
    N = B * T
    x = {"q": torch.randn(B, T, 22, 6, generator=gen), "d": [], "bi": [], "bj": [], "coords": [], "valid": []}
    for grp in s["groups"]:
        K, P = grp["K"], grp["P"]
        x["d"].append(torch.randn(N, K, P, s["pair_features"], generator=gen))
        x["bi"].append(torch.randint(0, s["embedding_rows"], (N, K, P), generator=gen))
        x["bj"].append(torch.randint(0, s["embedding_rows"], (N, K, P), generator=gen))
        x["coords"].append(torch.rand(N, K, P, 2 * s["sensor_coordinates"], generator=gen))
        x["valid"].append(torch.ones(N, K, P, dtype=torch.bool))
    x["geo_source"] = [torch.randn(B, S, s["geometry_features"], generator=gen) for S in s["regions"]]
    x["geo_target"] = [torch.randn(B, S, s["geometry_features"], generator=gen) for S in s["regions"]]
    x["geo_bones"] = [torch.randint(0, s["embedding_rows"], (B, S), generator=gen) for S in s["regions"]]
    x["geo_coords"] = [torch.rand(B, S, s["sensor_coordinates"], generator=gen) for S in s["regions"]]
    x["geo_valid_source"] = x["geo_valid_target"] = [torch.ones(B, S, dtype=torch.bool) for S in s["regions"]]
    x["ee"] = torch.randn(B, T, s["end_effector_sensors"], 3, generator=gen)
    return x


# ---- parity with the C++ network (bench_meshret --parity PRESET DIR) ----

PARITY_VERSION = 2  # 2: per-sensor embedding rows and coordinates (as_released)
REGIONS = ["body", "head", "arms", "legs"]  # meshret/model.cpp's geometry regions, in region_sensors() order


def block_pointnet_name(rest):
    """nn::BlockPointNet's parameter -> the twin's: "blocks.K.mix.*" is the 4th Linear of block K."""
    return re.sub(r"^blocks\.(\d+)\.mix\.", r"blocks.\1.3.", rest)


def norm_mlp_name(rest):
    """nn::NormMLP's "K.*" (Linear K) and "normK.*" -> the twin's Sequential (norm_mlp) entries 4K and 4K + 1."""
    m = re.fullmatch(r"(norm)?(\d+)\.(weight|bias)", rest)
    return m and "%d.%s" % (4 * int(m[2]) + (1 if m[1] else 0), m[3])


def twin_name(name, s):
    """The twin's parameter name for a C++ one (nn::Module::named_parameters()), or None."""
    groups = [g["name"] for g in s["groups"]]
    m = re.fullmatch(r"dmi\.(\w+)\.per_(sensor|frame)\.(.+)", name)
    if m and m[1] in groups:
        return "per_%s.%d.%s" % (m[2], groups.index(m[1]), block_pointnet_name(m[3]))
    m = re.fullmatch(r"geometry\.(\w+)\.(.+)", name)
    if m and m[1] in REGIONS:
        return "geometry.%d.%s" % (REGIONS.index(m[1]), block_pointnet_name(m[2]))
    m = re.fullmatch(r"motion_encoder\.(\d+)\.(weight|bias)", name)  # nn::MLP's Linear K: Sequential entry 2K
    if m:
        return "motion.%d.%s" % (2 * int(m[1]), m[2])
    m = re.fullmatch(r"extra\.(ee_velocity|root_rotation)\.(.+)", name)
    if m:
        rest = norm_mlp_name(m[2])
        return rest and "%s.%s" % (m[1], rest)
    for cpp, twin in [("bone_embedding.", "bone_embedding."), ("dmi.proj.", "dmi_proj."),
                      ("geometry.proj.", "geometry_proj."), ("encoder.", "encoder."), ("decoder.", "decoder."),
                      ("head.", "head.")]:
        if name.startswith(cpp):
            return twin + name[len(cpp):]
    return None


def load_cpp_weights(model, arrays, s):
    """Copies every C++ parameter (arrays "param.NAME") into the twin by twin_name; fails naming the
    parameter when one has no twin, the shapes differ, or a twin parameter gets no value.
    Returns {C++ name: twin parameter}."""
    twin = dict(model.named_parameters())
    mapped, given = {}, set()
    for key in arrays.files:
        if not key.startswith("param."):
            continue
        name = key[len("param."):]
        tn = twin_name(name, s)
        if tn is None or tn not in twin:
            sys.exit("meshret_torch.py --parity: the C++ parameter %s has no twin parameter (mapped to %s)" % (
                name, tn))
        value = torch.from_numpy(arrays[key])
        if tuple(value.shape) != tuple(twin[tn].shape):
            sys.exit("meshret_torch.py --parity: the C++ parameter %s is %s, the twin's %s is %s" % (
                name, list(value.shape), tn, list(twin[tn].shape)))
        if tn in given:
            sys.exit("meshret_torch.py --parity: two C++ parameters map to the twin's %s" % tn)
        with torch.no_grad():
            twin[tn].copy_(value)
        mapped[name] = twin[tn]
        given.add(tn)
    unset = [n for n in twin if n not in given]
    if unset:
        sys.exit("meshret_torch.py --parity: no C++ parameter for the twin's %s" % ", ".join(unset))
    return mapped


def parity_inputs(arrays, s):
    """The twin's inputs from the C++ forward's (bench_meshret --parity): per pair the embedding rows
    and the coordinates of its sensors i and j, interleaved (c_i[0], c_j[0], c_i[1], c_j[1], ..:
    [l_i, l_j, phi_i / 2 pi, phi_j / 2 pi], or as released the same of t, cos phi, sin phi), per
    region the features, rows, coordinates and masks of its sensors: what MeshRetModel::forward
    gathers, gathered again here."""
    def get(key):
        return torch.from_numpy(arrays[key])
    rows, coords = get("sensor.embedding").long(), get("sensor.coords")
    x = {"q": get("input.q_source"), "ee": get("input.ee_velocity_source"),
         "d": [], "bi": [], "bj": [], "coords": [], "valid": []}
    for grp in s["groups"]:
        i, j = get("input.%s.i" % grp["name"]).long(), get("input.%s.j" % grp["name"]).long()
        x["d"].append(get("input.%s.d" % grp["name"]))
        x["bi"].append(rows[i])
        x["bj"].append(rows[j])
        x["coords"].append(torch.stack([coords[i], coords[j]], dim=-1).flatten(-2))
        x["valid"].append(get("input.%s.valid" % grp["name"]) != 0)
    regions = [get("region.%d" % r).long() for r in range(len(s["regions"]))]
    x["geo_bones"] = [rows[idx].expand(x["q"].shape[0], -1) for idx in regions]
    x["geo_coords"] = [coords[idx].expand(x["q"].shape[0], -1, -1) for idx in regions]
    for side in ("source", "target"):
        features, valid = get("input.geometry_" + side), get("input.valid_" + side) != 0
        x["geo_" + side] = [features[:, idx] for idx in regions]
        x["geo_valid_" + side] = [valid[:, idx] for idx in regions]
    return x


def parity(directory, tolerance):
    """Loads the C++ network's weights into the twin, runs its inputs in float64 and compares the
    outputs (eval mode under no_grad, train mode), the loss mean(out^2) and its gradient with
    respect to every parameter. A tensor agrees when max |twin - C++| <= tolerance * max |C++|
    (its own scale; at least 1e-6 for tensors near zero). Exits 1 on any disagreement."""
    with open(os.path.join(directory, "shapes.json")) as f:
        s = json.load(f)
    arrays = numpy.load(os.path.join(directory, "parity.npz"))
    version = int(arrays["parity_version"]) if "parity_version" in arrays.files else None
    if version != PARITY_VERSION:
        sys.exit("meshret_torch.py --parity: %s/parity.npz is version %s, this script reads %d: rerun "
                 "bench_meshret --parity with the bench_meshret of this source tree" % (
                     directory, version, PARITY_VERSION))
    torch.set_default_dtype(torch.float64)
    model = MeshRet(s)
    params = load_cpp_weights(model, arrays, s)
    x = parity_inputs(arrays, s)
    model.eval()
    with torch.no_grad():
        out_eval = model(x)
    model.train()
    out = model(x)
    loss = out.square().mean()
    loss.backward()

    checks = [("output.eval", out_eval), ("output.train", out), ("loss", loss)]
    checks += [("grad." + name, p.grad) for name, p in params.items()]
    failures, worst_rel, worst_abs = [], {}, {}
    print("%-70s %12s %12s %12s" % ("tensor", "max |C++|", "max abs err", "rel err"))
    for key, got in checks:
        want = torch.from_numpy(arrays[key])
        if got is None:
            failures.append(key + ": the twin has no gradient")
            continue
        if tuple(got.shape) != tuple(want.shape):
            failures.append("%s: the twin's shape %s, the C++ %s" % (key, list(got.shape), list(want.shape)))
            continue
        scale = want.abs().max().item()
        err = (got.detach() - want).abs().max().item()
        rel = err / max(scale, 1e-6)
        kind = key.split(".")[0]
        worst_rel[kind] = max(worst_rel.get(kind, (0, "")), (rel, key))
        worst_abs[kind] = max(worst_abs.get(kind, (0, "")), (err, key))
        print("%-70s %12.3e %12.3e %12.3e%s" % (key, scale, err, rel, "" if rel <= tolerance else "  MISMATCH"))
        if not rel <= tolerance:  # also NaN
            failures.append("%s: relative error %.3e > %.1e" % (key, rel, tolerance))
    for kind in sorted(worst_rel):
        print("parity %-6s worst relative error %.3e (%s), worst absolute error %.3e (%s)" % (
            kind, *worst_rel[kind], *worst_abs[kind]))
    print("parity %s (head %s, %s, extra inputs %s, as released %s): %d tensors, %d parameters mapped, tolerance "
          "%.0e of each tensor's scale: %s" % (s["preset"], s["head"], s["activation"],
                                              "on" if s["extra_inputs"] else "off", "on" if s["as_released"] else "off",
                                              len(checks), len(params), tolerance,
                                              "MISMATCH" if failures else "same"))
    for f in failures:
        print("  " + f)
    sys.exit(1 if failures else 0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shapes", help="the JSON of bench_meshret --shapes PRESET")
    parser.add_argument("--parity", metavar="DIR",
                        help="compare with the C++ network's outputs and gradients in DIR (bench_meshret --parity "
                             "PRESET DIR); exit 0 if the same, 1 if not")
    parser.add_argument("--tolerance", type=float, default=1e-8,
                        help="--parity: the largest error allowed, relative to each tensor's largest value")
    parser.add_argument("--batch", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--check-parameters", action="store_true",
                        help="only build the twin and exit 0 if its parameter count is the C++ network's, 1 if not")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.parity:
        parity(args.parity, args.tolerance)
    if not args.shapes:
        parser.error("give --shapes or --parity")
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
