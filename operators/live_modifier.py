# SPDX-License-Identifier: GPL-3.0-or-later
"""The live modifier: a Geometry Nodes "carrier" in the stack, fed by Python.

Python cannot add a modifier type (``../shared/reference/blender-notes.md``
§2), so each Subdivision Schemes modifier is a real ``NODES`` modifier whose
node group (shared, tagged ``CARRIER_TAG``) outputs one of two hidden result
objects through Object Info: the viewport result, or the render result when
Geometry Nodes' *Is Viewport* is false (rendering). Python writes the
subdivided cage into those result meshes:

- the cage is the object's own mesh (object mode) or its edit BMesh (edit
  mode), with its relative shape keys mixed in; modifiers *above* the carrier
  are not seen (``modifiers_above`` names them, the panel warns);
- the settings are a ``SubdivisionSchemesSettings`` in the cage object's
  collection ``subdivision_schemes_modifiers``, so they are saved, undone and
  animated with the cage (hidden objects' animation is not evaluated);
- a ``depsgraph_update_post`` handler notices edits of a cage's mesh and
  schedules an update: debounced through ``bpy.app.timers`` in the UI,
  immediately in background mode (no event loop runs timers there);
- an update reads the cage and compares it with the last input: nothing
  changed -> nothing is written (this is what stops the handler from looping
  on its own writes); only positions changed -> the cached ``Refiner`` maps
  them through its stencils and only positions are written; anything else ->
  a new ``Refiner`` and a full write;
- nothing runs while a render job runs; render results are refreshed when the
  UI is idle, and before a render starts if they are stale.
"""

import threading
import time

import numpy as np

import bmesh
import bpy
from bpy.app.handlers import persistent
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty,
                       PointerProperty, StringProperty)

from .. import schemes
from .mesh_io import (bmesh_to_polymesh, mesh_to_polymesh, polymesh_to_mesh,
                      read_vertex_groups, vertex_groups_of, write_vertex_groups)
from .object_subdivide import (BOUNDARY_ITEMS, CONFIRM_FACES, SCHEME_ITEMS,
                               UV_SMOOTH_ITEMS, scheme_label)

CARRIER_TAG = "subdivision_schemes_carrier"
CARRIER_NAME = "Subdivision Schemes Carrier"
VIEWPORT_SOCKET = "Viewport Result"
RENDER_SOCKET = "Render Result"
RESULT_PREFIX = ".Subdivision Schemes"    # dot: hidden from ID lists
DEBOUNCE_S = 0.02                         # viewport: coalesce one burst of edits
RENDER_IDLE_S = 1.0                       # render result: after this long idle
MAX_LEVELS = 6

# Scheme option -> settings property: "<scheme>_<option>" when that exists
# (options whose default differs per scheme), else "<option>".
def option_property(scheme_name, option):
    own = f"{scheme_name}_{option}"
    return own if own in SubdivisionSchemesSettings.__annotations__ else option


def scheme_options(settings):
    """The scheme's own options, read from the settings."""
    scheme = schemes.catalog.get_scheme(settings.scheme)
    return {opt: getattr(settings, option_property(scheme.name, opt))
            for opt in scheme.options}


# ================================================================= settings
def _on_setting_changed(self, context):
    if not _state.busy:
        schedule(self.id_data, full=True)


def _setting(prop, **kwargs):
    return prop(update=_on_setting_changed, **kwargs)


class SubdivisionSchemesResult(bpy.types.PropertyGroup):
    """Marks a hidden result object and the cage it belongs to."""

    is_result: BoolProperty(default=False, options={'HIDDEN'})
    owner: PointerProperty(type=bpy.types.Object, options={'HIDDEN'},
                           description="The cage object whose modifier this serves")


class SubdivisionSchemesSettings(bpy.types.PropertyGroup):
    """Settings of one live modifier, in the cage object's collection
    ``subdivision_schemes_modifiers`` (named after the modifier), so that they
    are saved, undone and animated with the cage."""

    viewport_result: PointerProperty(type=bpy.types.Object, options={'HIDDEN'})
    render_result: PointerProperty(type=bpy.types.Object, options={'HIDDEN'})

    scheme: _setting(EnumProperty, name="Scheme", items=SCHEME_ITEMS,
                     default="catmull_clark", description="Subdivision scheme")
    levels: _setting(IntProperty, name="Levels Viewport", default=1, min=0,
                     max=MAX_LEVELS, description="Number of subdivisions in the viewport")
    render_levels: _setting(IntProperty, name="Render", default=2, min=0,
                            max=MAX_LEVELS, description="Number of subdivisions when rendering")
    use_creases: _setting(BoolProperty, name="Use Creases", default=True,
                          description="Use the mesh's edge and vertex creases")
    boundary: _setting(EnumProperty, name="Boundary Smooth", items=BOUNDARY_ITEMS,
                       default="edge_only", description="How open boundaries are smoothed")
    uv_smooth: _setting(EnumProperty, name="UV Smooth", items=UV_SMOOTH_ITEMS,
                        default="preserve_boundaries",
                        description="How UV maps are smoothed (schemes with "
                                    "face-varying smoothing)")
    use_limit_surface: _setting(BoolProperty, name="Use Limit Surface", default=False,
                                description="Place vertices on the scheme's limit surface")
    # Adaptive: the viewport result tessellated on the limit surface from the
    # active camera (Catmull-Clark and Loop; operators/adaptive.py).
    use_adaptive: _setting(BoolProperty, name="Adaptive (Camera)", default=False,
                           description="Viewport: refine by projected size in the active "
                                       "camera, on the limit surface, crack-free "
                                       "(Catmull-Clark and Loop)")
    adaptive_pixels: _setting(FloatProperty, name="Pixel Tolerance", default=8.0, min=0.1,
                              soft_max=64.0,
                              description="Largest projected size of a face, in pixels")
    adaptive_max_level: _setting(IntProperty, name="Max Level", default=4, min=0,
                                 max=MAX_LEVELS, description="Finest adaptive level")
    # Scheme options (see option_property).
    triangulate: _setting(BoolProperty, name="Triangulate", default=True,
                          description="Triangulate quads and n-gons first (triangle schemes)")
    quadrangulate: _setting(BoolProperty, name="Quadrangulate", default=True,
                            description="Split non-quads into quads first (Kobbelt)")
    loop_beta: _setting(EnumProperty, name="Beta", default="loop",
                        items=(("loop", "Loop", "Loop's original vertex weight"),
                               ("warren", "Warren", "Warren's simplified vertex weight")),
                        description="Vertex weight formula")
    butterfly_tension: _setting(FloatProperty, name="Tension", default=0.0,
                                soft_min=-0.0625, soft_max=0.1,
                                description="Butterfly tension w (0: modified butterfly)")
    butterfly_variant: _setting(EnumProperty, name="Variant", default="modified",
                                items=(("modified", "Modified", "Zorin et al. 1996"),
                                       ("classic", "Classic", "Dyn, Levin, Gregory 1990")),
                                description="Butterfly rule set")
    kobbelt_tension: _setting(FloatProperty, name="Tension", default=1.0 / 16.0,
                              min=0.0, max=(5 ** 0.5 - 1) / 8,
                              description="Kobbelt's 4-point tension w")
    doo_sabin_weights: _setting(EnumProperty, name="Weights", default="doo_sabin",
                                items=(("doo_sabin", "Doo-Sabin", "Doo-Sabin's weights"),
                                       ("catmull_clark", "Catmull-Clark",
                                        "Catmull-Clark's weights")),
                                description="Corner point weights")


# ============================================================ carrier group
def is_carrier(mod):
    return (mod.type == 'NODES' and mod.node_group is not None
            and bool(mod.node_group.get(CARRIER_TAG)))


def carriers(obj):
    return [mod for mod in obj.modifiers if is_carrier(mod)]


def carrier_group():
    """The shared node group (built once per file)."""
    for group in bpy.data.node_groups:
        if group.get(CARRIER_TAG) and group.library is None:
            return group
    group = bpy.data.node_groups.new(CARRIER_NAME, "GeometryNodeTree")
    group[CARRIER_TAG] = 1
    iface = group.interface
    iface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    iface.new_socket(VIEWPORT_SOCKET, in_out="INPUT", socket_type="NodeSocketObject")
    iface.new_socket(RENDER_SOCKET, in_out="INPUT", socket_type="NodeSocketObject")
    iface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, link = group.nodes, group.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    viewport_info = nodes.new("GeometryNodeObjectInfo")
    render_info = nodes.new("GeometryNodeObjectInfo")
    for info in (viewport_info, render_info):
        info.transform_space = 'ORIGINAL'
    is_viewport = nodes.new("GeometryNodeIsViewport")
    switch = nodes.new("GeometryNodeSwitch")
    switch.input_type = 'GEOMETRY'
    link(group_in.outputs[VIEWPORT_SOCKET], viewport_info.inputs["Object"])
    link(group_in.outputs[RENDER_SOCKET], render_info.inputs["Object"])
    link(is_viewport.outputs[0], switch.inputs["Switch"])
    link(render_info.outputs["Geometry"], switch.inputs["False"])
    link(viewport_info.outputs["Geometry"], switch.inputs["True"])
    link(switch.outputs[0], group_out.inputs[0])
    for x, node in enumerate((group_in, viewport_info, switch, group_out)):
        node.location = (220 * x, 0)
    render_info.location, is_viewport.location = (220, -220), (220, 200)
    return group


def _socket_id(group, name):
    for item in group.interface.items_tree:
        if getattr(item, "in_out", None) == "INPUT" and item.name == name:
            return item.identifier
    raise KeyError(f"{group.name!r} has no input {name!r}")


def result_objects(mod):
    """(viewport, render) objects the carrier's sockets show (or None)."""
    group = mod.node_group
    return (_socket_value(mod, _socket_id(group, VIEWPORT_SOCKET)),
            _socket_value(mod, _socket_id(group, RENDER_SOCKET)))


def _socket_value(mod, key):
    inputs = _modifier_inputs(mod)
    return getattr(inputs, key).value if inputs is not None else mod.get(key)


def _set_socket(mod, name, obj):
    key = _socket_id(mod.node_group, name)
    if _socket_value(mod, key) != obj:
        inputs = _modifier_inputs(mod)
        if inputs is not None:
            getattr(inputs, key).value = obj
        else:
            mod[key] = obj


def _modifier_inputs(mod):
    """Blender 5.1+: ``mod.properties.inputs.<identifier>.value``; older
    versions keep the values as ID properties, ``mod[identifier]``."""
    properties = getattr(mod, "properties", None)
    return getattr(properties, "inputs", None)


def settings_of(mod):
    """The settings entry of a carrier on its cage (None if it has none yet)."""
    viewport = result_objects(mod)[0]
    entries = mod.id_data.subdivision_schemes_modifiers
    for entry in entries:
        if viewport is not None and entry.viewport_result == viewport:
            return entry
    return entries.get(mod.name)


def owned_results(mod):
    """(viewport, render) result objects the carrier's settings name."""
    settings = settings_of(mod)
    if settings is None:
        return result_objects(mod)
    return settings.viewport_result, settings.render_result


def _new_result_object(cage, mod, role):
    name = f"{RESULT_PREFIX} {role.title()} {cage.name} {mod.name}"
    obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
    _mark_result(obj, cage)
    return obj


def _mark_result(obj, cage):
    obj.subdivision_schemes_result.is_result = True
    obj.subdivision_schemes_result.owner = cage


def _copy_result_object(obj, cage):
    copy = obj.copy()
    copy.data = obj.data.copy()
    _mark_result(copy, cage)
    return copy


def _copy_settings(source, target):
    for name in SubdivisionSchemesSettings.__annotations__:
        setattr(target, name, getattr(source, name))


def add_modifier(cage, scheme, name=None):
    """Add a live modifier to ``cage`` and compute its result; returns it."""
    mod = cage.modifiers.new(name or f"{scheme_label(scheme)} Subdivision", 'NODES')
    mod.node_group = carrier_group()
    mod.show_in_editmode = True       # like Subdivision Surface: shown while editing
    with _state.quiet():
        settings = cage.subdivision_schemes_modifiers.add()
        settings.name = mod.name
        settings.scheme = scheme
        settings.viewport_result = _new_result_object(cage, mod, "viewport")
        settings.render_result = _new_result_object(cage, mod, "render")
        _set_socket(mod, VIEWPORT_SOCKET, settings.viewport_result)
    update(cage, mod, render=True)
    return mod


def remove_modifier(cage, mod):
    """Remove a live modifier, its settings and its result objects."""
    results = [obj for obj in (*owned_results(mod), *result_objects(mod)) if obj is not None]
    settings = settings_of(mod)
    with _state.quiet():
        _remove_settings(cage, settings)
        cage.modifiers.remove(mod)
    _remove_results(results)


def _remove_settings(cage, settings):
    if settings is not None:
        entries = cage.subdivision_schemes_modifiers
        entries.remove(list(entries).index(settings))


def _remove_results(results):
    """Remove result objects (and their meshes) no remaining carrier refers to.

    Checked against the carriers, not ``ID.users``: Blender 5.3 still counts
    the user of a modifier that was just removed."""
    referenced = set()
    for obj in bpy.data.objects:
        for mod in carriers(obj) if obj.type == 'MESH' else ():
            referenced.update(o.name for o in (*result_objects(mod), *owned_results(mod))
                              if o is not None)
    for name in {obj.name for obj in results} - referenced:
        obj = bpy.data.objects.get(name)
        if obj is None or not obj.subdivision_schemes_result.is_result:
            continue
        mesh = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    _state.forget_missing()


def claim_results(cage, mod, claimed):
    """Settings and result objects of the carrier's own; returns the settings.

    A duplicated object (Shift+D, Alt+D) copies its settings but still points
    at the original's result objects; a duplicated modifier points at them too
    and has no settings. The first carrier keeps the objects, any other gets
    copies (and a copy of the settings). ``claimed`` holds the result objects
    already taken in this pass."""
    viewport = result_objects(mod)[0]
    settings = settings_of(mod)
    if settings is None or (viewport is not None and viewport.name in claimed):
        source = settings
        settings = cage.subdivision_schemes_modifiers.add()
        if source is not None:
            _copy_settings(source, settings)
        else:
            source_cage = viewport.subdivision_schemes_result.owner if viewport else None
            for entry in (source_cage.subdivision_schemes_modifiers if source_cage else ()):
                if entry.viewport_result == viewport:
                    _copy_settings(entry, settings)
        settings.viewport_result = settings.render_result = None
    settings.name = mod.name
    for role in ("viewport", "render"):
        prop = f"{role}_result"
        obj = getattr(settings, prop)
        if obj is None:
            obj = _new_result_object(cage, mod, role)
        elif obj.subdivision_schemes_result.owner != cage or obj.name in claimed:
            obj = _copy_result_object(obj, cage)
        if getattr(settings, prop) != obj:
            setattr(settings, prop, obj)
        claimed.add(obj.name)
    _set_socket(mod, VIEWPORT_SOCKET, settings.viewport_result)
    return settings


# ================================================================ the cage
def modifiers_above(cage, mod):
    """Names of enabled modifiers above ``mod``: the carrier does not see them."""
    names = []
    for other in cage.modifiers:
        if other == mod:
            break
        if other.show_viewport or other.show_render:
            names.append(other.name)
    return names


def read_cage(cage):
    """The cage as a PolyMesh: edit BMesh in edit mode, else the mesh with its
    relative shape keys mixed in."""
    mesh = cage.data
    groups = cage if len(cage.vertex_groups) else None
    if mesh.is_editmode:
        return bmesh_to_polymesh(bmesh.from_edit_mesh(mesh), vertex_groups=groups)
    pm = mesh_to_polymesh(mesh, vertex_groups=groups)
    mixed = shape_key_positions(cage)
    if mixed is not None:
        pm.positions = mixed
    return pm


def shape_key_positions(cage):
    """Positions with relative shape keys mixed (Blender's rule: basis +
    sum of value * (key - relative key), times the key's vertex group), or
    None when there is nothing to mix. Absolute keys are not evaluated."""
    key = cage.data.shape_keys
    if key is None or not key.use_relative or len(key.key_blocks) < 2:
        return None
    blocks = key.key_blocks
    n = len(cage.data.vertices)

    def coords(block):
        values = np.empty(n * 3, dtype=np.float32)
        block.data.foreach_get("co", values)
        return values.reshape(n, 3).astype(np.float64)

    if cage.show_only_shape_key:
        active = blocks[cage.active_shape_key_index]
        return coords(active) if not active.mute else coords(key.reference_key)
    result = coords(key.reference_key)
    groups = None                   # read once (a Python pass over the vertices)
    for block in blocks:
        if block == key.reference_key or block.mute or block.value == 0.0:
            continue
        delta = (coords(block) - coords(block.relative_key)) * block.value
        if block.vertex_group:
            groups = read_vertex_groups(cage) if groups is None else groups
            delta *= _key_weights(groups, block.vertex_group, n)[:, None]
        result += delta
    return result


def _key_weights(groups, name, n):
    """(n,) weights of vertex group ``name`` ({name: weights} of
    ``read_vertex_groups``), 0 for non-members (how a shape key's vertex group
    scales it); zeros if there is no such group."""
    weights = groups.get(name)
    return np.zeros(n) if weights is None else np.nan_to_num(weights, nan=0.0)


# ================================================================== update
class _Entry:
    """What one result object was last computed from."""

    def __init__(self):
        self.cage = None        # PolyMesh the result was computed from
        self.key = None         # settings the refiner was built with
        self.refiner = None
        self.error = None
        self.tessellator = None  # adaptive: schemes.adaptive.AdaptiveTessellator
        self.levels = None      # adaptive: the patch levels last written


class _State:
    def __init__(self):
        self.entries = {}       # (result object name, levels role) -> _Entry
        self.pending = {}       # cage object name -> True when a full update is due
        self.render_stale = set()
        self.busy = False
        self.rendering = False
        self.timing = {}        # last update's timings (seconds), for the panel and bench
        self.camera_key = None  # adaptive: the camera state last seen by the handler

    def entry(self, name):
        return self.entries.setdefault(name, _Entry())

    def forget(self):
        self.entries.clear()
        self.pending.clear()
        self.render_stale.clear()

    def forget_missing(self):
        for name in [n for n in self.entries if n not in bpy.data.objects]:
            del self.entries[name]

    class _Quiet:
        def __init__(self, state):
            self.state = state

        def __enter__(self):
            self.was, self.state.busy = self.state.busy, True

        def __exit__(self, *exc):
            self.state.busy = self.was

    def quiet(self):
        """Block the handlers and setting callbacks while we write."""
        return self._Quiet(self)


_state = _State()


def error_of(mod):
    """The last error of this carrier's update, or None."""
    viewport, _render = result_objects(mod)
    entry = _state.entries.get(viewport.name) if viewport is not None else None
    return entry.error if entry is not None else None


def _settings_key(settings, levels):
    return (settings.scheme, levels, settings.use_creases, settings.boundary,
            settings.uv_smooth, settings.use_limit_surface,
            tuple(sorted(scheme_options(settings).items())))


def _core_options(settings):
    return dict(boundary=settings.boundary, limit=settings.use_limit_surface,
                use_creases=settings.use_creases, uv_smooth=settings.uv_smooth,
                **scheme_options(settings))


def _same_except_positions(a, b):
    """True when two PolyMeshes differ at most in their positions."""
    if a is None or b is None or a.n_vertices != b.n_vertices:
        return False
    arrays = ("face_offsets", "corner_verts", "edges", "edge_creases", "vertex_creases")
    if not all(_equal(getattr(a, n), getattr(b, n)) for n in arrays):
        return False
    for field in ("uv_maps", "point_attributes", "corner_attributes",
                  "face_attributes", "edge_attributes"):
        da, db = getattr(a, field), getattr(b, field)
        if da.keys() != db.keys() or not all(_equal(da[k], db[k]) for k in da):
            return False
    return True


def _equal(a, b):
    """Array equality; NaN equals NaN (vertex-group weights use NaN for "not
    a member")."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if np.issubdtype(a.dtype, np.floating) and np.issubdtype(b.dtype, np.floating):
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def _write_positions(mesh, positions):
    mesh.attributes["position"].data.foreach_set(
        "vector", np.ascontiguousarray(positions, dtype=np.float32).ravel())
    mesh.update()


def _write_full(target, pm, cage_mesh):
    mesh = target.data
    polymesh_to_mesh(pm, mesh)
    groups = vertex_groups_of(pm)
    if groups or len(target.vertex_groups):
        # No operators inside depsgraph handlers: the per-group ``add`` path.
        write_vertex_groups(target, mesh, groups, use_operator=False)
    mesh.materials.clear()
    for material in cage_mesh.materials:
        mesh.materials.append(material)


def _compute(target, settings, levels, cage_pm, cage_mesh):
    """Bring one result object up to date with ``cage_pm``; returns what was done:
    "none", "positions" or "full"."""
    entry = _state.entry(target.name)
    key = _settings_key(settings, levels)
    if entry.key == key and entry.cage is not None and entry.error is None:
        if np.array_equal(entry.cage.positions, cage_pm.positions) and \
                _same_except_positions(entry.cage, cage_pm):
            return "none"
        # Same topology: the cached stencils apply. The scheme's preparation is
        # kept too, so triangle schemes keep their quad diagonals while the
        # cage is dragged (no flicker); a topology or settings change
        # re-chooses them (the shorter diagonal of the cage at that time).
        if entry.refiner is not None and _same_except_positions(entry.cage, cage_pm):
            _write_positions(target.data, entry.refiner.evaluate(cage_pm.positions))
            entry.cage = cage_pm
            return "positions"
    entry.key, entry.cage, entry.error = key, cage_pm, None
    try:
        if levels == 0:
            entry.refiner = None
            result = cage_pm
        else:
            entry.refiner = schemes.Refiner(cage_pm, settings.scheme, levels,
                                            **_core_options(settings))
            result = entry.refiner.result()
    except schemes.SubdivisionError as err:
        entry.refiner, entry.error = None, str(err)
        result = cage_pm      # show the cage, not nothing; the panel shows the error
    _write_full(target, result, cage_mesh)
    return "full"


ADAPTIVE_SCHEMES = schemes.LIMIT_SCHEMES   # adaptive tessellation: the limit evaluator


def uses_adaptive(settings):
    return settings.use_adaptive and settings.scheme in ADAPTIVE_SCHEMES


def _adaptive_camera(cage):
    """The camera dict for the cage in the active scene's camera (None: no
    camera, the uniform viewport levels are used)."""
    from .adaptive import camera_of
    scene = bpy.context.scene
    return camera_of(scene, cage) if scene is not None else None


def _compute_adaptive(target, settings, cage_pm, cage_mesh, camera):
    """The viewport result tessellated adaptively (schemes/surface/adaptive.py). The
    tessellator (limit evaluator) is kept while the cage is unchanged; a camera
    move only re-chooses the patch levels and writes when they changed."""
    from ..schemes.surface.adaptive import AdaptiveTessellator
    entry = _state.entry(target.name)
    key = ("adaptive", settings.scheme, settings.use_creases, settings.boundary,
           tuple(sorted(scheme_options(settings).items())))
    same_cage = (entry.key == key and entry.cage is not None
                 and np.array_equal(entry.cage.positions, cage_pm.positions)
                 and _same_except_positions(entry.cage, cage_pm))
    if not same_cage:
        entry.key, entry.cage, entry.error, entry.refiner = key, cage_pm, None, None
        entry.tessellator, entry.levels = None, None
        try:
            entry.tessellator = AdaptiveTessellator(
                cage_pm, settings.scheme, boundary=settings.boundary,
                use_creases=settings.use_creases, **scheme_options(settings))
        except schemes.SubdivisionError as err:
            entry.error = str(err)
            _write_full(target, cage_pm, cage_mesh)
            return "full"
    elif entry.tessellator is None:
        return "none"                 # refused cage: already showing it
    tess = entry.tessellator
    try:
        max_level = max(settings.adaptive_max_level, tess.patch_level)
        levels = tess.patch_levels(max_level=max_level, camera=camera,
                                   pixel_tolerance=settings.adaptive_pixels)
        if entry.levels is not None and np.array_equal(levels, entry.levels):
            return "none"
        result = tess.tessellate(levels)
    except schemes.SubdivisionError as err:
        entry.error, entry.levels = str(err), None
        _write_full(target, cage_pm, cage_mesh)
        return "full"
    entry.levels, entry.error = levels, None
    _write_full(target, result, cage_mesh)
    return "full"


def camera_fingerprint(scene):
    """What an adaptive result depends on besides the cage: the active camera's
    matrix, lens, sensor, type and clip start, and the render resolution."""
    cam = scene.camera if scene is not None else None
    if cam is None or cam.type != 'CAMERA':
        return None
    data, render = cam.data, scene.render
    return (cam.name, tuple(round(x, 7) for row in cam.matrix_world for x in row),
            data.type, data.lens, data.sensor_width, data.sensor_height, data.sensor_fit,
            data.ortho_scale, data.clip_start, render.resolution_x, render.resolution_y,
            render.resolution_percentage, render.pixel_aspect_x, render.pixel_aspect_y)


def update(cage, mod, *, render=None, claimed=None):
    """Bring the carrier's result(s) up to date now. ``render=None``: the render
    result too in background mode, else only mark it stale. Returns the action
    taken for the viewport result ("none", "positions", "full")."""
    started = time.perf_counter()
    with _state.quiet():
        settings = claim_results(cage, mod, set() if claimed is None else claimed)
        viewport, render_obj = settings.viewport_result, settings.render_result
        adaptive = uses_adaptive(settings)
        same_levels = settings.render_levels == settings.levels and not adaptive
        _set_socket(mod, RENDER_SOCKET, viewport if same_levels else render_obj)
        cage_pm = read_cage(cage)
        read = time.perf_counter()
        camera = _adaptive_camera(cage) if adaptive else None
        if camera is not None:
            action = _compute_adaptive(viewport, settings, cage_pm, cage.data, camera)
        else:
            action = _compute(viewport, settings, settings.levels, cage_pm, cage.data)
        if not same_levels:
            if render or (render is None and not use_timers()):
                _compute(render_obj, settings, settings.render_levels, cage_pm, cage.data)
                _state.render_stale.discard(cage.name)
            elif action != "none":
                _state.render_stale.add(cage.name)
                _schedule_render()
    _state.timing = {"read": read - started, "total": time.perf_counter() - started,
                     "action": action}
    return action


def update_object(cage, render=None):
    claimed = set()
    for mod in carriers(cage):
        update(cage, mod, render=render, claimed=claimed)


# ============================================================== scheduling
def schedule(cage, full=False):
    """Update ``cage``'s carriers soon (UI) or now (background)."""
    if _state.rendering:
        return
    if not use_timers():
        _safe_update(cage.name)
        return
    _state.pending[cage.name] = _state.pending.get(cage.name, False) or full
    if not bpy.app.timers.is_registered(_flush):
        bpy.app.timers.register(_flush, first_interval=DEBOUNCE_S)


def use_timers():
    """Timers run only with an event loop, i.e. not in background mode."""
    return not bpy.app.background


def _safe_update(name, render=None):
    cage = bpy.data.objects.get(name)
    if cage is None or cage.type != 'MESH':
        return
    try:
        update_object(cage, render=render)
    except Exception as err:       # a handler must never raise into Blender
        print(f"Subdivision Schemes: update of {name!r} failed: {err!r}")


def _flush():
    if _rendering_now():
        return 0.25                   # try again after the render
    names, _state.pending = list(_state.pending), {}
    for name in names:
        _safe_update(name)
    return None


def _schedule_render():
    if not use_timers():
        return
    if bpy.app.timers.is_registered(_flush_render):
        bpy.app.timers.unregister(_flush_render)
    bpy.app.timers.register(_flush_render, first_interval=RENDER_IDLE_S)


def _flush_render():
    if _rendering_now():
        return RENDER_IDLE_S
    refresh_render_results()
    return None


def refresh_render_results():
    names, _state.render_stale = list(_state.render_stale), set()
    for name in names:
        _safe_update(name, render=True)


def _rendering_now():
    return _state.rendering or bpy.app.is_job_running('RENDER')


# ================================================================ handlers
@persistent
def on_depsgraph_update(scene, depsgraph):
    if _state.busy or _rendering_now():
        return
    meshes = set()
    for update_ in depsgraph.updates:
        data = update_.id.original
        if isinstance(data, bpy.types.Mesh) and update_.is_updated_geometry:
            meshes.add(data.name)
        elif isinstance(data, bpy.types.Key) and data.user is not None:
            meshes.add(data.user.name)
    moved = set()           # objects whose transform changed (adaptive results)
    for update_ in depsgraph.updates:
        obj = update_.id.original
        if not isinstance(obj, bpy.types.Object) or obj.type != 'MESH':
            continue
        mods = carriers(obj)
        if not mods:
            continue
        new = any(_needs_claim(obj, mod) for mod in mods)
        if new or (obj.data is not None and obj.data.name in meshes):
            schedule(obj)
        elif update_.is_updated_transform:
            moved.add(obj.name)
    _schedule_adaptive(scene, moved)


def _schedule_adaptive(scene, moved):
    """Adaptive results follow the camera: when the active camera (or the
    render resolution) changed since the last look, or an adaptive cage moved,
    schedule those cages. The fingerprint, not the update list, decides, so our
    own writes (which do not move the camera) never schedule again."""
    key = camera_fingerprint(scene)
    camera_changed = key != _state.camera_key
    _state.camera_key = key
    if not camera_changed and not moved:
        return
    for obj in scene.objects if scene is not None else ():
        if obj.type != 'MESH' or (not camera_changed and obj.name not in moved):
            continue
        settings = [settings_of(mod) for mod in carriers(obj)]
        if any(entry is not None and uses_adaptive(entry) for entry in settings):
            schedule(obj)


def _needs_claim(cage, mod):
    viewport = result_objects(mod)[0]
    return (viewport is None or settings_of(mod) is None
            or viewport.subdivision_schemes_result.owner != cage
            or viewport.name not in _state.entries)


@persistent
def on_frame_change(scene, depsgraph=None):
    """Animated settings or shape keys: the fingerprint check skips the rest."""
    if _state.busy or _rendering_now():
        return
    for obj in scene.objects:
        if obj.type == 'MESH' and carriers(obj):
            schedule(obj)


@persistent
def on_render_init(scene, *args):
    # Before the render's depsgraph is built: refresh stale render results,
    # only when this is the main thread (a headless or command-line render).
    if threading.current_thread() is threading.main_thread():
        refresh_render_results()
    _state.rendering = True


@persistent
def on_render_end(scene, *args):
    _state.rendering = False


@persistent
def on_file_or_undo(*args):
    """IDs were replaced (load, undo, redo): the cache refers to old data."""
    _state.forget()


HANDLERS = (("depsgraph_update_post", on_depsgraph_update),
            ("frame_change_post", on_frame_change),
            ("render_init", on_render_init),
            ("render_complete", on_render_end),
            ("render_cancel", on_render_end),
            ("load_post", on_file_or_undo),
            ("undo_post", on_file_or_undo),
            ("redo_post", on_file_or_undo))


def register_handlers():
    for name, function in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if function not in handlers:
            handlers.append(function)


def unregister_handlers():
    for name, function in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while function in handlers:
            handlers.remove(function)
    for timer in (_flush, _flush_render):
        if bpy.app.timers.is_registered(timer):
            bpy.app.timers.unregister(timer)
    _state.forget()


# =============================================================== operators
class OBJECT_OT_subdivision_schemes_add_modifier(bpy.types.Operator):
    """Add a live Subdivision Schemes modifier to the active object"""

    bl_idname = "object.subdivision_schemes_add_modifier"
    bl_label = "Add Subdivision Schemes Modifier"
    bl_options = {'REGISTER', 'UNDO'}

    scheme: EnumProperty(name="Scheme", items=SCHEME_ITEMS, default="catmull_clark")

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.library is None

    def execute(self, context):
        obj = context.object
        mod = add_modifier(obj, self.scheme)
        error = error_of(mod)
        if error:
            self.report({'WARNING'}, f"{mod.name}: {error}")
        return {'FINISHED'}


def _carrier_poll(context):
    obj = context.object
    return obj is not None and obj.type == 'MESH' and any(carriers(obj))


class OBJECT_OT_subdivision_schemes_apply_modifier(bpy.types.Operator):
    """Apply a Subdivision Schemes modifier: its result becomes the mesh"""

    bl_idname = "object.subdivision_schemes_apply_modifier"
    bl_label = "Apply Subdivision Schemes Modifier"
    bl_options = {'REGISTER', 'UNDO'}

    modifier: StringProperty(name="Modifier")

    @classmethod
    def poll(cls, context):
        return context.mode == 'OBJECT' and _carrier_poll(context)

    def invoke(self, context, event):
        mod = context.object.modifiers.get(self.modifier)
        settings = settings_of(mod) if mod is not None else None
        if settings is not None:
            faces = predicted_faces(context.object, settings, settings.levels)
            if faces is not None and faces > CONFIRM_FACES:
                return context.window_manager.invoke_confirm(
                    self, event, title="Apply a heavy result?",
                    message=f"{faces:,} faces", confirm_text="Apply")
        return self.execute(context)

    def execute(self, context):
        obj = context.object
        mod = obj.modifiers.get(self.modifier)
        if mod is None or not is_carrier(mod):
            self.report({'ERROR'}, f"{obj.name!r} has no Subdivision Schemes modifier "
                                   f"{self.modifier!r}")
            return {'CANCELLED'}
        result = apply_modifier(obj, mod)
        if isinstance(result, str):
            self.report({'ERROR'}, result)
            return {'CANCELLED'}
        self.report({'INFO'}, f"Applied {self.modifier}: {len(obj.data.polygons):,} faces")
        return {'FINISHED'}


def apply_modifier(cage, mod):
    """Apply: update now (viewport levels, as Blender's Apply), then let Blender
    apply the carrier and drop the result objects. Returns None or an error."""
    update(cage, mod, render=False)
    error = error_of(mod)
    if error:
        return f"{mod.name}: {error}"
    results = [obj for obj in (*owned_results(mod), *result_objects(mod)) if obj is not None]
    settings = settings_of(mod)
    name = mod.name
    with _state.quiet(), bpy.context.temp_override(object=cage, active_object=cage):
        try:
            bpy.ops.object.modifier_apply(modifier=name)
        except RuntimeError as err:          # e.g. "cannot be applied to multi-user data"
            return f"{name}: {str(err).removeprefix('Error: ').strip()}"
        _remove_settings(cage, settings)
    _remove_results(results)
    return None


class OBJECT_OT_subdivision_schemes_remove_modifier(bpy.types.Operator):
    """Remove a Subdivision Schemes modifier and its hidden result objects"""

    bl_idname = "object.subdivision_schemes_remove_modifier"
    bl_label = "Remove Subdivision Schemes Modifier"
    bl_options = {'REGISTER', 'UNDO'}

    modifier: StringProperty(name="Modifier")

    @classmethod
    def poll(cls, context):
        return _carrier_poll(context)

    def execute(self, context):
        mod = context.object.modifiers.get(self.modifier)
        if mod is None or not is_carrier(mod):
            return {'CANCELLED'}
        remove_modifier(context.object, mod)
        return {'FINISHED'}


def predicted_faces(cage, settings, levels):
    """Faces the result will have (None if the cage is refused)."""
    try:
        return schemes.predict_faces(read_cage(cage), settings.scheme, levels,
                                     **scheme_options(settings))
    except schemes.SubdivisionError:
        return None


CLASSES = (SubdivisionSchemesResult, SubdivisionSchemesSettings,
           OBJECT_OT_subdivision_schemes_add_modifier,
           OBJECT_OT_subdivision_schemes_apply_modifier,
           OBJECT_OT_subdivision_schemes_remove_modifier)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Object.subdivision_schemes_result = PointerProperty(
        type=SubdivisionSchemesResult, options={'HIDDEN'})
    bpy.types.Object.subdivision_schemes_modifiers = CollectionProperty(
        type=SubdivisionSchemesSettings, options={'HIDDEN'})
    register_handlers()


def unregister():
    unregister_handlers()
    del bpy.types.Object.subdivision_schemes_modifiers
    del bpy.types.Object.subdivision_schemes_result
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
