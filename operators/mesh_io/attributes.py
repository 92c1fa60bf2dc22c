# SPDX-License-Identifier: GPL-3.0-or-later
"""The attribute tables of the mesh transfer: Blender data types and the
dtypes they are read into and written from, the names with a PolyMesh field
of their own, and the bulk readers and writers (``foreach_get`` /
``foreach_set`` on C-contiguous float32 / int32 buffers, a memcpy in Blender)."""

import numpy as np

from ... import schemes

F32 = np.float32
I32 = np.int32
F64 = np.float64
I64 = np.int64


SEAM = "uv_seam"                      # the PolyMesh edge attribute name
SEAM_NAMES = ("uv_seam", ".uv_seam")  # Blender 5.0, Blender 4.x

# Blender data type -> (property for foreach_get/set, components, buffer dtype,
# dtype inside the PolyMesh). INT8 stays int8 so it is written back as INT8.
ATTRIBUTE_TYPES = {
    "FLOAT": ("value", 1, F32, F64),
    "INT": ("value", 1, I32, I64),
    "INT8": ("value", 1, np.int8, np.int8),
    "BOOLEAN": ("value", 1, np.bool_, np.bool_),
    "FLOAT2": ("vector", 2, F32, F64),
    "FLOAT_VECTOR": ("vector", 3, F32, F64),
    "FLOAT_COLOR": ("color", 4, F32, F64),
    "INT32_2D": ("value", 2, I32, I64),
}

# Names read into dedicated PolyMesh fields, never as generic attributes.
HANDLED_NAMES = {"position", "crease_edge", "crease_vert", "material_index",
                 "sharp_face", "sharp_edge", *SEAM_NAMES}


DOMAIN_FIELDS = (("POINT", "point_attributes"), ("CORNER", "corner_attributes"),
                 ("FACE", "face_attributes"), ("EDGE", "edge_attributes"))

# Face and edge attributes Blender knows by name: written only when not all zero.
BUILTIN_TYPES = {"FACE": {"material_index": "INT", "sharp_face": "BOOLEAN"},
             "EDGE": {"sharp_edge": "BOOLEAN", SEAM: "BOOLEAN"}}


def attribute_plan(pm):
    """(name, data type, domain, values) for every attribute to write."""
    plan, seen = [], {"position", "crease_edge", "crease_vert", *SEAM_NAMES}
    for uv_name, values in pm.uv_maps.items():
        _shaped(values, 2, f"UV map {uv_name!r}")
        seen.add(uv_name)
    for domain, field in DOMAIN_FIELDS:
        builtin = BUILTIN_TYPES.get(domain, {})
        for attr_name, values in getattr(pm, field).items():
            if attr_name.startswith("."):
                continue
            values = np.asarray(values)
            if attr_name in builtin:
                if np.any(values):   # absent means 0 / False to Blender
                    plan.append((attr_name, builtin[attr_name], domain, values))
                continue
            if attr_name in seen or attr_name in HANDLED_NAMES:
                raise schemes.GeometryError(f"{domain.lower()} attribute {attr_name!r} clashes "
                                    f"with another attribute of that name")
            seen.add(attr_name)
            plan.append((attr_name, _data_type(values, attr_name), domain, values))
    return plan


def buffer(values, dtype):
    """A flat C-contiguous array of ``dtype`` (no copy when it already is one)."""
    return np.ascontiguousarray(values, dtype=dtype).reshape(-1)


def read_values(attr, prop, count, dtype):
    out = np.empty(count, dtype=dtype)
    attr.data.foreach_get(prop, out)
    return out.astype(_TYPES_INSIDE.get(np.dtype(dtype), dtype), copy=False)


_TYPES_INSIDE = {np.dtype(F32): F64, np.dtype(I32): I64}


def read_or_rna(attrs, name, prop, count, dtype, collection, rna_prop):
    """Read attribute ``name``; fall back to the RNA property when it is missing."""
    attr = attrs.get(name)
    if attr is not None:
        return read_values(attr, prop, count, dtype)
    out = np.empty(count, dtype=dtype)
    collection.foreach_get(rna_prop, out)
    return out.astype(_TYPES_INSIDE.get(np.dtype(dtype), dtype), copy=False)


def read_optional(attrs, name, domain, prop, count, dtype):
    """Read attribute ``name`` on ``domain``; zeros when the mesh has none."""
    attr = attrs.get(name)
    if attr is None or attr.domain != domain:
        return np.zeros(count, dtype=_TYPES_INSIDE.get(np.dtype(dtype), dtype))
    return read_values(attr, prop, count, dtype)


def write_values(attr, prop, values, dtype):
    attr.data.foreach_set(prop, buffer(values, dtype))


def new_attribute(mesh, name, data_type, domain, values):
    attr = mesh.attributes.new(name, data_type, domain)
    if attr.name != name:   # Blender renamed it: the name is reserved or taken
        mesh.attributes.remove(attr)
        raise schemes.GeometryError(f"cannot create {domain.lower()} attribute {name!r}")
    prop, width, dtype, _ = ATTRIBUTE_TYPES[data_type]
    if dtype is I32 or dtype is np.int8:
        _check_int_range(values, dtype, name)
    write_values(attr, prop, values, dtype)


def _check_int_range(values, dtype, name):
    values = np.asarray(values)
    if values.size and values.dtype.kind in "iu":
        info = np.iinfo(dtype)
        if values.min() < info.min or values.max() > info.max:
            raise schemes.GeometryError(f"attribute {name!r} has values outside the "
                                f"{np.dtype(dtype).name} range Blender stores")


def _shaped(values, width, what):
    values = np.asarray(values)
    if values.ndim != 2 or values.shape[1] != width:
        raise schemes.GeometryError(f"{what} must have shape (n, {width}), got {values.shape}")
    return values


def _data_type(values, name):
    """The Blender data type for an attribute array, from its dtype and shape."""
    shape = values.shape[1:]
    if shape == (1,):
        shape = ()
    kind = values.dtype.kind
    if kind == "b" and shape == ():
        return "BOOLEAN"
    if kind in "iu":
        if shape == ():
            return "INT8" if values.dtype == np.int8 else "INT"
        if shape == (2,):
            return "INT32_2D"
    if kind == "f":
        found = {(): "FLOAT", (2,): "FLOAT2", (3,): "FLOAT_VECTOR",
                 (4,): "FLOAT_COLOR"}.get(shape)
        if found:
            return found
    raise schemes.GeometryError(f"attribute {name!r} has dtype {values.dtype} and shape "
                        f"{values.shape}, which no Blender attribute type stores")


def seam_attribute(mesh, values):
    """The seam attribute, created under the name this Blender uses.

    Blender 5.0 calls it ``uv_seam``, 4.x ``.uv_seam``. Marking one seam
    through RNA makes Blender create it under its own name, with no version
    table to keep up to date.
    """
    mesh.edges[int(np.flatnonzero(values)[0])].use_seam = True
    for name in SEAM_NAMES:
        attr = mesh.attributes.get(name)
        if attr is not None:
            return attr
    raise schemes.GeometryError("Blender stores seams under an unknown attribute name")
