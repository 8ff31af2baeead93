#!/usr/bin/python3
"""Writes the PyTorch parity fixtures of tests/nn/test_torch_parity.cpp.

Regenerate (from the repository's top; Debian's python3-torch 1.13 lives in /usr/bin/python3,
not in the pyenv python3 that may come first on PATH):

    /usr/bin/python3 tools/make_torch_fixtures.py [OUT_DIR]      # default tests/fixtures/torch

(--float64-reference recomputes the expected values in float64, for diagnosis only; see
REFERENCE_DTYPE below.)

Each case builds one small float32 layer with fixed seeds, sets every parameter (biases and
LayerNorm scales included) to random values so that none of them is trivially 0 or 1, runs it
forward on random inputs, and backpropagates sum(output * upstream) for a random upstream
gradient. Dropout is 0 and every module is in eval mode. One file per case, in the project's
checkpoint format (nn/checkpoint.h, written here with struct), holding:

    metadata   case, torch_version, description, and the configuration (heads, activation, ...)
    input.X         the inputs (x; query, key, value; x, memory)
    mask.X          boolean masks as int64 0/1, PyTorch's convention (1 = blocked)
    param.NAME      the parameters, under nn/'s names (which are PyTorch's)
    upstream        the upstream gradient, shaped as the output
    output          the layer's output
    grad.input.X    d sum(output * upstream) / d input X
    grad.param.NAME d sum(output * upstream) / d parameter NAME

The optimiser cases (adam, adamw) hold instead param.NAME (the starting values), grad1.NAME and
grad2.NAME (the gradients given to step 1 and step 2), and step1.NAME, step2.NAME (the parameters
after each step), with lr, beta1, beta2, eps, weight_decay in the metadata.

tests/fixtures/torch/README.md lists the cases.
"""

import copy
import os
import struct
import sys

import torch

MAGIC = b"MESHRETC"
VERSION = 1
DTYPE_CODE = {torch.float32: 0, torch.float64: 1, torch.int64: 2}


def fnv1a(data, h=0xCBF29CE484222325):
    for byte in data:
        h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def pack_str(s):
    b = s.encode("utf-8")
    return struct.pack("<I", len(b)) + b


def write_checkpoint(path, metadata, tensors):
    """metadata: dict str -> str; tensors: list of (name, tensor), float32 or int64."""
    out = bytearray(MAGIC)
    out += struct.pack("<I", VERSION)
    out += struct.pack("<I", len(metadata))
    for key in sorted(metadata):  # the C++ writer keeps a std::map, so sorted keys
        out += pack_str(key) + pack_str(str(metadata[key]))
    out += struct.pack("<Q", len(tensors))
    names = set()
    for name, t in tensors:
        assert name not in names, name
        names.add(name)
        t = t.detach().contiguous().cpu()
        data = t.numpy().astype(t.numpy().dtype.newbyteorder("<")).tobytes()
        out += pack_str(name)
        out += struct.pack("<BB", DTYPE_CODE[t.dtype], t.dim())
        out += struct.pack("<%dq" % t.dim(), *t.shape)
        out += struct.pack("<QQ", len(data), fnv1a(data))
        out += data
    out += struct.pack("<Q", fnv1a(out))
    with open(path, "wb") as f:
        f.write(out)


def randomise(module, scale=0.5):
    """Every parameter to Normal(0, scale), LayerNorm weights to 1 + Normal(0, scale)."""
    with torch.no_grad():
        for sub in module.modules():
            for name, p in sub.named_parameters(recurse=False):
                p.copy_(torch.randn_like(p) * scale)
                if isinstance(sub, torch.nn.LayerNorm) and name == "weight":
                    p.add_(1.0)


def mask_tensor(m):
    return m.to(torch.int64)


def causal_mask(n):
    return torch.triu(torch.ones(n, n, dtype=torch.bool), diagonal=1)


def alignment_mask(n, prefix=1):
    """nn::alignment_mask: query i may attend to keys j < prefix and j == i."""
    j = torch.arange(n)
    allowed = (j[None, :] < prefix) | (j[None, :] == j[:, None])
    return ~allowed


def random_mask(lq, lk, p=0.4):
    """A random blocked-pairs mask with at least one open key per query."""
    m = torch.rand(lq, lk) < p
    for i in range(lq):
        if bool(m[i].all()):
            m[i, torch.randint(lk, ())] = False
    return m


# float32 (the fixtures as committed) or float64: with --float64-reference the outputs and
# gradients are recomputed in float64 from the same float32 inputs, parameters and upstream
# gradient, then rounded to float32. That version measures how far nn's float32 results are from
# the exact ones, apart from PyTorch's own float32 rounding (a diagnostic; not committed).
REFERENCE_DTYPE = torch.float32


def forward_backward(module, inputs, run, upstream=None):
    leaves = {k: v.clone().requires_grad_(True) for k, v in inputs.items()}
    out = run(module, **leaves)
    if upstream is None:
        upstream = torch.randn_like(out)
    (out * upstream.to(out.dtype)).sum().backward()
    grads = {k: v.grad for k, v in leaves.items()}
    param_grads = {k: p.grad for k, p in module.named_parameters()}
    return leaves, out, upstream, grads, param_grads


def layer_case(name, description, module, inputs, run, metadata=None, masks=None):
    """Runs `run(module, **inputs)` and returns the checkpoint contents for a layer case."""
    module.eval()
    leaves, out, upstream, grads, param_grads = forward_backward(module, inputs, run)
    if REFERENCE_DTYPE == torch.float64:
        exact = copy.deepcopy(module).double()
        _, out, _, grads, param_grads = forward_backward(exact, {k: v.double() for k, v in inputs.items()}, run,
                                                         upstream)
    tensors = [("input." + k, v) for k, v in leaves.items()]
    tensors += [("mask." + k, mask_tensor(m)) for k, m in (masks or {}).items()]
    tensors += [("param." + k, p) for k, p in module.named_parameters()]
    tensors += [("upstream", upstream), ("output", out.float())]
    tensors += [("grad.input." + k, g.float()) for k, g in grads.items()]
    tensors += [("grad.param." + k, g.float()) for k, g in param_grads.items()]
    meta = {"case": name, "description": description, "torch_version": torch.__version__,
            "reference": "float64" if REFERENCE_DTYPE == torch.float64 else "float32"}
    meta.update(metadata or {})
    return meta, tensors


def case_linear():
    torch.manual_seed(1)
    m = torch.nn.Linear(5, 3)
    randomise(m)
    return layer_case("linear", "nn.Linear(5, 3) on x [2, 4, 5]", m, {"x": torch.randn(2, 4, 5)},
                      lambda m, x: m(x))


def case_layer_norm():
    torch.manual_seed(2)
    m = torch.nn.LayerNorm(6, eps=1e-5)
    randomise(m)
    return layer_case("layer_norm", "nn.LayerNorm(6, eps 1e-5) on x [2, 3, 6]", m,
                      {"x": torch.randn(2, 3, 6) * 2 + 0.5}, lambda m, x: m(x), {"eps": "1e-05"})


def mha_case(name, description, seed, lq, lk, attn_mask=None, key_padding_mask=None, causal=False):
    torch.manual_seed(seed)
    d, heads, B = 8, 2, 2
    m = torch.nn.MultiheadAttention(d, heads, dropout=0.0, batch_first=True)
    randomise(m)
    inputs = {"query": torch.randn(B, lq, d), "key": torch.randn(B, lk, d), "value": torch.randn(B, lk, d)}
    masks = {}
    if causal:
        attn_mask = causal_mask(lq)
    if attn_mask is not None:
        masks["attn_mask"] = attn_mask
    if key_padding_mask is not None:
        masks["key_padding_mask"] = key_padding_mask

    def run(m, query, key, value):
        out, _ = m(query, key, value, key_padding_mask=key_padding_mask, attn_mask=attn_mask, need_weights=False)
        return out

    meta = {"d": d, "heads": heads, "causal": int(causal)}
    return layer_case(name, description, m, inputs, run, meta, masks)


def case_mha_no_mask():
    return mha_case("mha_no_mask", "nn.MultiheadAttention(8, 2 heads, batch_first), B 2, Lq = Lk = 5, no mask", 3, 5, 5)


def case_mha_key_padding():
    kpm = torch.zeros(2, 6, dtype=torch.bool)
    kpm[0, 5] = True
    kpm[1, 3:] = True
    return mha_case("mha_key_padding", "MultiheadAttention, B 2, Lq 4, Lk 6, key_padding_mask (batch 0 pads key 5, "
                    "batch 1 keys 3..5)", 4, 4, 6, key_padding_mask=kpm)


def case_mha_causal():
    return mha_case("mha_causal", "MultiheadAttention, B 2, L 5, causal attn_mask (triu, diagonal 1); the test uses "
                    "AttentionMasks::causal", 5, 5, 5, causal=True)


def case_mha_alignment():
    return mha_case("mha_alignment", "MultiheadAttention, B 2, L 6, attn_mask = nn::alignment_mask(6, 1)", 6, 6, 6,
                    attn_mask=alignment_mask(6, 1))


def case_mha_cross_mask():
    torch.manual_seed(7)
    mask = random_mask(4, 7)
    kpm = torch.zeros(2, 7, dtype=torch.bool)
    kpm[1, 6] = True
    # Keep every query row of every batch open somewhere after combining both masks.
    for i in range(4):
        if bool((mask[i] | kpm[1]).all()):
            mask[i, 0] = False
    return mha_case("mha_cross_mask", "MultiheadAttention cross-attention, B 2, Lq 4, Lk 7, a random boolean attn_mask "
                    "[4, 7] and a key_padding_mask (batch 1 pads key 6)", 8, 4, 7, attn_mask=mask, key_padding_mask=kpm)


def encoder_case(name, activation, seed, causal):
    torch.manual_seed(seed)
    d, heads, ff, B, L = 8, 2, 16, 2, 5
    m = torch.nn.TransformerEncoderLayer(d, heads, dim_feedforward=ff, dropout=0.0, activation=activation,
                                         batch_first=True, norm_first=False)
    randomise(m)
    mask = causal_mask(L) if causal else None
    masks = {"src_mask": mask} if causal else {}
    description = "nn.TransformerEncoderLayer(d 8, 2 heads, ff 16, %s, post-norm, dropout 0), x [2, 5, 8]%s" % (
        activation, ", causal src_mask" if causal else "")
    return layer_case(name, description, m, {"x": torch.randn(B, L, d)}, lambda m, x: m(x, src_mask=mask),
                      {"d": d, "heads": heads, "ff": ff, "activation": activation, "causal": int(causal)}, masks)


def case_encoder_relu():
    return encoder_case("encoder_relu", "relu", 9, causal=False)


def case_encoder_gelu():
    return encoder_case("encoder_gelu", "gelu", 10, causal=True)


def case_decoder():
    torch.manual_seed(11)
    d, heads, ff, B, Lq, Lk = 8, 2, 16, 2, 5, 6
    m = torch.nn.TransformerDecoderLayer(d, heads, dim_feedforward=ff, dropout=0.0, activation="relu",
                                         batch_first=True, norm_first=False)
    randomise(m)
    tgt_mask = causal_mask(Lq)
    memory_mask = random_mask(Lq, Lk)
    description = ("nn.TransformerDecoderLayer(d 8, 2 heads, ff 16, relu, post-norm, dropout 0), x [2, 5, 8], "
                   "memory [2, 6, 8], causal tgt_mask, random boolean memory_mask [5, 6]")
    return layer_case("decoder", description, m, {"x": torch.randn(B, Lq, d), "memory": torch.randn(B, Lk, d)},
                      lambda m, x, memory: m(x, memory, tgt_mask=tgt_mask, memory_mask=memory_mask),
                      {"d": d, "heads": heads, "ff": ff, "activation": "relu"},
                      {"tgt_mask": tgt_mask, "memory_mask": memory_mask})


def case_conv1d():
    torch.manual_seed(12)
    m = torch.nn.Conv1d(3, 4, kernel_size=4, stride=2, padding=1)
    randomise(m)
    return layer_case("conv1d", "nn.Conv1d(3, 4, kernel 4, stride 2, padding 1), x [2, 3, 9] -> [2, 4, 4]", m,
                      {"x": torch.randn(2, 3, 9)}, lambda m, x: m(x),
                      {"in_channels": 3, "out_channels": 4, "kernel": 4, "stride": 2, "padding": 1})


def case_pointnet():
    torch.manual_seed(13)
    m = torch.nn.Sequential(torch.nn.Linear(5, 8), torch.nn.ReLU(), torch.nn.Linear(8, 8), torch.nn.ReLU())
    randomise(m)
    # Sequential names its Linears "0" and "2"; nn::PointNet's MLP names them "mlp.0", "mlp.1".
    names = {"0.weight": "mlp.0.weight", "0.bias": "mlp.0.bias", "2.weight": "mlp.1.weight", "2.bias": "mlp.1.bias"}
    meta, tensors = layer_case("pointnet", "nn::PointNet(5, width 8, depth 2, relu): Linear-ReLU-Linear-ReLU then max "
                               "over the points, x [2, 3, 7, 5] -> [2, 3, 8]", m, {"x": torch.randn(2, 3, 7, 5)},
                               lambda m, x: m(x).max(dim=-2).values, {"in": 5, "width": 8, "depth": 2})
    renamed = []
    for name, t in tensors:
        for old, new in names.items():
            if name in ("param." + old, "grad.param." + old):
                name = name.replace(old, new)
        renamed.append((name, t))
    return meta, renamed


def adam_case(name, decoupled):
    torch.manual_seed(14 if decoupled else 15)
    params = {"a": torch.randn(3, 4), "b": torch.randn(5)}
    grads = [{k: torch.randn_like(v) for k, v in params.items()} for _ in range(2)]
    lr, betas, eps, wd = 1e-2, (0.9, 0.999), 1e-8, 0.1
    leaves = {k: v.clone().requires_grad_(True) for k, v in params.items()}
    cls = torch.optim.AdamW if decoupled else torch.optim.Adam
    opt = cls(list(leaves.values()), lr=lr, betas=betas, eps=eps, weight_decay=wd, foreach=False)
    tensors = [("param." + k, v) for k, v in params.items()]
    for step, g in enumerate(grads, start=1):
        for k, p in leaves.items():
            p.grad = g[k].clone()
        opt.step()
        tensors += [("grad%d.%s" % (step, k), g[k]) for k in params]
        tensors += [("step%d.%s" % (step, k), p.detach().clone()) for k, p in leaves.items()]
    meta = {"case": name, "torch_version": torch.__version__,
            "description": "torch.optim.%s(lr 1e-2, betas (0.9, 0.999), eps 1e-8, weight_decay 0.1, foreach off), two "
                           "parameters a [3, 4] and b [5], two steps with given gradients" % cls.__name__,
            "lr": repr(lr), "beta1": repr(betas[0]), "beta2": repr(betas[1]), "eps": repr(eps), "weight_decay": repr(wd)}
    return meta, tensors


CASES = {
    "linear": case_linear,
    "layer_norm": case_layer_norm,
    "mha_no_mask": case_mha_no_mask,
    "mha_key_padding": case_mha_key_padding,
    "mha_causal": case_mha_causal,
    "mha_alignment": case_mha_alignment,
    "mha_cross_mask": case_mha_cross_mask,
    "encoder_relu": case_encoder_relu,
    "encoder_gelu": case_encoder_gelu,
    "decoder": case_decoder,
    "conv1d": case_conv1d,
    "pointnet": case_pointnet,
    "adam": lambda: adam_case("adam", decoupled=False),
    "adamw": lambda: adam_case("adamw", decoupled=True),
}


def main():
    global REFERENCE_DTYPE
    args = sys.argv[1:]
    if "--float64-reference" in args:
        args.remove("--float64-reference")
        REFERENCE_DTYPE = torch.float64
    here = os.path.dirname(os.path.abspath(__file__))
    out_dir = args[0] if args else os.path.join(here, "..", "tests", "fixtures", "torch")
    os.makedirs(out_dir, exist_ok=True)
    torch.set_num_threads(1)  # reproducible sums
    for name, make in CASES.items():
        meta, tensors = make()
        path = os.path.join(out_dir, name + ".ckpt")
        write_checkpoint(path, meta, tensors)
        print("%-16s %6d bytes  %s" % (name, os.path.getsize(path), meta["description"]))


if __name__ == "__main__":
    main()
