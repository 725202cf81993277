"""A message layout compiled into Python pack/decode functions, cantools' arithmetic inlined."""

from cantools.database.conversion import IdentityConversion, LinearConversion, LinearIntegerConversion

INF = float("inf")


class OutOfRange(Exception):
    """A value a compiled packer refuses: beyond limits (checked packers) or NaN."""


def constant(value) -> str:
    """Exact source text of an int or finite float ``value``, else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value or value in (INF, -INF):
        return None
    return repr(value)


def _inline(namespace, name, value) -> str:
    """Literal of ``value`` if exact, else ``name`` bound in ``namespace``."""
    text = constant(value)
    if text is None:
        namespace[name] = value
        return name
    return f"({text})"


def _raw_lines(i, conversion, offset, scale) -> list:
    """Source turning ``v{i}`` (DBC units) into raw ``r{i}`` as ``conversion`` does."""
    kind = type(conversion)
    if kind is IdentityConversion:
        return [f"r{i} = round(v{i})"]
    if kind is LinearConversion:
        return [f"r{i} = round((v{i} - {offset}) / {scale})"]
    if kind is LinearIntegerConversion:
        return [f"r{i} = v{i} - {offset}", f"q, m = divmod(r{i}, {scale})", f"r{i} = round(q if m == 0 else r{i} / {scale})"]
    return [f"r{i} = to_raw_{i}(v{i})"]


def _limit_lines(i, clip, low, high) -> list:
    """Source clipping (``clip``) or refusing ``v{i}`` beyond [low, high]; NaN refused."""
    if not clip:
        return [f"if not {low} <= v{i} <= {high}:", "    raise OutOfRange"]
    return [f"if v{i} < {low}:", f"    v{i} = {low}", f"elif v{i} > {high}:", f"    v{i} = {high}",
            f"elif not {low} <= v{i} <= {high}:", "    raise OutOfRange"]


def _build(name, lines, namespace):
    """Function ``name`` compiled from ``lines`` with ``namespace`` as globals."""
    namespace = {**namespace, "OutOfRange": OutOfRange, "__builtins__": {"round": round, "divmod": divmod, "int": int}}
    exec(compile("\n".join(lines) + "\n", f"<compiled {name}>", "exec"), namespace)  # noqa: S102 - our own source
    return namespace[name]


def compile_packer(fields, length, base=0, clip=False, by_name=False):
    """Packer of values (DBC units) into a ``length``-byte payload.

    ``fields``: (name, shift, mask, conversion, low, high); ``base``: other signals' bits.
    """
    namespace = {}
    lines = ["def pack(values):" if by_name else f"def pack({', '.join(f'v{i}' for i in range(len(fields)))}):"]
    word = [str(int(base))]
    for i, (name, shift, mask, conversion, low, high) in enumerate(fields):
        namespace[f"to_raw_{i}"] = conversion.numeric_scaled_to_raw
        low, high = _inline(namespace, f"low_{i}", low), _inline(namespace, f"high_{i}", high)
        offset = _inline(namespace, f"offset_{i}", conversion.offset)
        scale = _inline(namespace, f"scale_{i}", conversion.scale)
        body = ([f"v{i} = values[{name!r}]"] if by_name else []) + _limit_lines(i, clip, low, high) + _raw_lines(
            i, conversion, offset, scale)
        lines += ["    " + line for line in body]
        word.append(f"((r{i} & {mask}) << {shift})")
    lines.append(f"    return ({' | '.join(word)}).to_bytes({length}, 'little')")
    return _build("pack", lines, namespace)


def compile_decoder(fields):
    """Decoder of a payload into signal -> value; ``fields``: (name, shift, mask, sign bit, scale, offset)."""
    namespace = {}
    lines = ["def decode(data):", "    word = int.from_bytes(data, 'little')"]
    values = []
    for i, (name, shift, mask, sign_bit, scale, offset) in enumerate(fields):
        scale, offset = _inline(namespace, f"scale_{i}", scale), _inline(namespace, f"offset_{i}", offset)
        lines.append(f"    r{i} = (word >> {shift}) & {mask}")
        if sign_bit:
            lines += [f"    if r{i} & {sign_bit}:", f"        r{i} -= {mask + 1}"]
        values.append(f"{name!r}: r{i} * {scale} + {offset}")
    lines.append("    return {" + ", ".join(values) + "}")
    return _build("decode", lines, namespace)
