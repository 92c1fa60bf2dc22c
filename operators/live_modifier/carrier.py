# SPDX-License-Identifier: GPL-3.0-or-later
"""The carrier: the shared Geometry Nodes group that shows a hidden result
object through Object Info (the viewport result, or the render result when
*Is Viewport* is false), and the sockets of a carrier modifier."""

import bpy

from .. import compat

__all__ = ["CARRIER_TAG", "CARRIER_NAME", "VIEWPORT_SOCKET", "RENDER_SOCKET", "is_carrier",
           "carriers", "carrier_group", "socket_id", "socket_value", "set_socket",
           "result_objects"]

CARRIER_TAG = "subdivision_schemes_carrier"
CARRIER_NAME = "Subdivision Schemes Carrier"
VIEWPORT_SOCKET = "Viewport Result"
RENDER_SOCKET = "Render Result"


def is_carrier(mod):
    return (mod.type == 'NODES' and mod.node_group is not None
            and bool(mod.node_group.get(CARRIER_TAG)))


def carriers(obj):
    """The object's Subdivision Schemes modifiers, in stack order."""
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


def socket_id(group, name):
    """The identifier of the group's input socket ``name``."""
    for item in group.interface.items_tree:
        if getattr(item, "in_out", None) == "INPUT" and item.name == name:
            return item.identifier
    raise KeyError(f"{group.name!r} has no input {name!r}")


def socket_value(mod, key):
    """The value of the carrier's input with identifier ``key``."""
    return compat.modifier_input(mod, key)


def set_socket(mod, name, obj):
    """Point the carrier's input ``name`` at ``obj``."""
    compat.set_modifier_input(mod, socket_id(mod.node_group, name), obj)


def result_objects(mod):
    """(viewport, render) objects the carrier's sockets show (or None)."""
    group = mod.node_group
    return (socket_value(mod, socket_id(group, VIEWPORT_SOCKET)),
            socket_value(mod, socket_id(group, RENDER_SOCKET)))
