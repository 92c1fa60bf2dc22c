# SPDX-License-Identifier: GPL-3.0-or-later
"""What differs between the Blender versions the extension supports (4.2 LTS
to 5.3), each in one place."""

__all__ = ["node_tree", "modifier_input", "set_modifier_input"]


def node_tree(block):
    """The shader node tree of a material or world. Blender 4.x creates it
    only when ``use_nodes`` is switched on; 5.0+ always has one."""
    if block.node_tree is None:
        block.use_nodes = True
    return block.node_tree


def _modifier_inputs(mod):
    """Blender 5.1+: ``mod.properties.inputs.<identifier>.value``; older
    versions keep a Geometry Nodes modifier's input values as ID properties,
    ``mod[identifier]``."""
    properties = getattr(mod, "properties", None)
    return getattr(properties, "inputs", None)


def modifier_input(mod, identifier):
    """The value of a Geometry Nodes modifier's input socket."""
    inputs = _modifier_inputs(mod)
    return getattr(inputs, identifier).value if inputs is not None else mod.get(identifier)


def set_modifier_input(mod, identifier, value):
    """Set a Geometry Nodes modifier's input socket (only when it changes)."""
    if modifier_input(mod, identifier) == value:
        return
    inputs = _modifier_inputs(mod)
    if inputs is not None:
        getattr(inputs, identifier).value = value
    else:
        mod[identifier] = value
