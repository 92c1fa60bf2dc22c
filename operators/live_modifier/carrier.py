# SPDX-License-Identifier: GPL-3.0-or-later
"""The carrier: the shared Geometry Nodes group of every live modifier.

It shows a hidden result object through Object Info (the viewport result, or
the render result when *Is Viewport* is false), and holds the settings as
inputs (``settings.SETTINGS``; menus through Menu Switch nodes, whose items
are numbered in order, so a menu's value is its item's index).  Hidden
object inputs name the results and the stack inputs (``stack.py``).
"""

import bpy

from .. import compat
from .settings import PANELS, SETTINGS, CarrierSettings

__all__ = ["CARRIER_TAG", "CARRIER_NAME", "CARRIER_VERSION", "VIEWPORT_SOCKET",
           "RENDER_SOCKET", "VIEWPORT_INPUT_SOCKET", "RENDER_INPUT_SOCKET", "OBJECT_SOCKETS",
           "is_carrier", "is_current", "carriers", "carrier_group", "socket_ids", "socket_id",
           "socket_value", "set_socket", "result_objects", "helper_objects", "settings_view",
           "read_setting", "write_setting", "setting_path"]

CARRIER_TAG = "subdivision_schemes_carrier"      # its value: the group's version
CARRIER_VERSION = 2                               # 1: settings on the object
CARRIER_NAME = "Subdivision Schemes Carrier"
VIEWPORT_SOCKET = "Viewport Result"
RENDER_SOCKET = "Render Result"
VIEWPORT_INPUT_SOCKET = "Viewport Input"
RENDER_INPUT_SOCKET = "Render Input"
OBJECT_SOCKETS = (VIEWPORT_SOCKET, RENDER_SOCKET, VIEWPORT_INPUT_SOCKET, RENDER_INPUT_SOCKET)
_SOCKET_TYPES = {"MENU": "NodeSocketMenu", "INT": "NodeSocketInt",
                 "FLOAT": "NodeSocketFloat", "BOOLEAN": "NodeSocketBool"}
_identifiers = {}         # node group session_uid -> {socket name: identifier}


def is_carrier(mod):
    return (mod.type == 'NODES' and mod.node_group is not None
            and bool(mod.node_group.get(CARRIER_TAG)))


def is_current(group):
    """True when the group has this version's inputs (older files: migrate.py)."""
    return group.get(CARRIER_TAG) == CARRIER_VERSION


def carriers(obj):
    """The object's Subdivision Schemes modifiers, in stack order."""
    return [mod for mod in obj.modifiers if is_carrier(mod)]


def carrier_group():
    """The shared node group of this version (built once per file)."""
    for group in bpy.data.node_groups:
        if group.library is None and is_current(group):
            return group
    return _build_group()


def _build_group():
    group = bpy.data.node_groups.new(CARRIER_NAME, "GeometryNodeTree")
    group[CARRIER_TAG] = CARRIER_VERSION
    iface = group.interface
    iface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    panels = {name: iface.new_panel(name, default_closed=True) for name in PANELS}
    for setting in SETTINGS:
        socket = iface.new_socket(setting.label, description=setting.description,
                                  in_out="INPUT", socket_type=_SOCKET_TYPES[setting.kind],
                                  parent=panels.get(setting.panel))
        for limit, value in setting.limits.items():
            setattr(socket, limit, value)
        if setting.kind != "MENU":
            socket.default_value = setting.default
    for name in OBJECT_SOCKETS:
        iface.new_socket(name, in_out="INPUT",
                         socket_type="NodeSocketObject").hide_in_modifier = True
    iface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, link = group.nodes, group.links.new
    group_in, group_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    _menus(group, group_in)
    infos = {}
    for name in (VIEWPORT_SOCKET, RENDER_SOCKET):
        infos[name] = nodes.new("GeometryNodeObjectInfo")
        infos[name].transform_space = 'ORIGINAL'
        link(group_in.outputs[name], infos[name].inputs["Object"])
    is_viewport = nodes.new("GeometryNodeIsViewport")
    switch = nodes.new("GeometryNodeSwitch")
    switch.input_type = 'GEOMETRY'
    link(is_viewport.outputs[0], switch.inputs["Switch"])
    link(infos[RENDER_SOCKET].outputs["Geometry"], switch.inputs["False"])
    link(infos[VIEWPORT_SOCKET].outputs["Geometry"], switch.inputs["True"])
    link(switch.outputs[0], group_out.inputs[0])
    group_in.location, group_out.location = (-400, 0), (500, 0)
    for y, name in enumerate((VIEWPORT_SOCKET, RENDER_SOCKET)):
        infos[name].location = (0, -220 * y)
    is_viewport.location, switch.location = (0, 220), (250, 0)
    return group


def _menus(group, group_in):
    """A Menu Switch per menu setting, its items in order (the first two
    renamed, so that item i has identifier i), its menu fed by the input."""
    for y, setting in enumerate(s for s in SETTINGS if s.kind == "MENU"):
        switch = group.nodes.new("GeometryNodeMenuSwitch")
        switch.label = setting.label
        switch.location = (-150, 300 + 160 * y)
        items = switch.enum_items
        for index, (_value, label, description) in enumerate(setting.items):
            item = items[index] if index < len(items) else items.new(label)
            item.name, item.description = label, description
        group.links.new(group_in.outputs[setting.label], switch.inputs[0])
        socket = next(item for item in group.interface.items_tree
                      if getattr(item, "in_out", None) == "INPUT" and item.name == setting.label)
        socket.default_value = _label_of(setting, setting.default)


def _label_of(setting, value):
    return next(label for key, label, _ in setting.items if key == value)


def socket_ids(group):
    """{input socket name: identifier} of a node group (cached per group)."""
    ids = _identifiers.get(group.session_uid)
    if ids is None:
        ids = _identifiers[group.session_uid] = {
            item.name: item.identifier for item in group.interface.items_tree
            if getattr(item, "in_out", None) == "INPUT"}
    return ids


def socket_id(group, name):
    """The identifier of the group's input socket ``name``."""
    try:
        return socket_ids(group)[name]
    except KeyError:
        raise KeyError(f"{group.name!r} has no input {name!r}") from None


def socket_value(mod, key):
    """The value of the carrier's input with identifier ``key``."""
    return compat.modifier_input(mod, key)


def set_socket(mod, name, obj):
    """Point the carrier's input ``name`` at ``obj``."""
    compat.set_modifier_input(mod, socket_id(mod.node_group, name), obj)


def result_objects(mod):
    """(viewport, render) objects the carrier's sockets show (or None)."""
    return tuple(socket_value(mod, socket_id(mod.node_group, name))
                 for name in (VIEWPORT_SOCKET, RENDER_SOCKET))


def helper_objects(mod):
    """Every helper object the carrier's sockets name (results and inputs;
    a group of an older version may lack the input sockets)."""
    ids = socket_ids(mod.node_group)
    found = (socket_value(mod, ids[name]) for name in OBJECT_SOCKETS if name in ids)
    return [obj for obj in found if obj is not None]


def read_setting(mod, setting):
    """One setting's value: menus as their item's key, the rest as stored."""
    value = socket_value(mod, socket_id(mod.node_group, setting.label))
    if setting.kind == "MENU":
        for index, (key, label, _description) in enumerate(setting.items):
            if value == label or (isinstance(value, int) and value == index):
                return key
        return setting.default          # not yet set: the default item
    if value is None:
        return setting.default
    return {"INT": int, "FLOAT": float, "BOOLEAN": bool}[setting.kind](value)


def write_setting(mod, setting, value):
    """Set one setting; a menu takes its item's key.  Tags the cage so the
    change reaches the depsgraph (and the handler) as a UI edit would."""
    if setting.kind == "MENU":
        keys = [key for key, _label, _description in setting.items]
        if value not in keys:
            raise ValueError(f"{setting.label} must be one of {keys}, got {value!r}")
        index = keys.index(value)
        value = compat.menu_value(mod, index, setting.items[index][1])
    else:
        value = {"INT": int, "FLOAT": float, "BOOLEAN": bool}[setting.kind](value)
    compat.set_modifier_input(mod, socket_id(mod.node_group, setting.label), value)
    mod.id_data.update_tag()


def setting_path(mod, key):
    """The RNA path of the setting ``key`` from the cage (to keyframe it)."""
    setting = next(s for s in SETTINGS if s.key == key)
    return compat.modifier_input_path(mod, socket_id(mod.node_group, setting.label))


def settings_view(mod):
    """The carrier's settings (``CarrierSettings``); writing one only tags the
    cage (``scheduling.settings_of`` also updates)."""
    return CarrierSettings(mod, read_setting, write_setting)
