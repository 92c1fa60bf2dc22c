# SPDX-License-Identifier: GPL-3.0-or-later
"""What differs between the Blender versions the extension supports (4.2 LTS
to 5.3), each in one place."""

__all__ = ["node_tree", "modifier_input", "set_modifier_input", "modifier_input_values",
           "modifier_input_path", "menu_value", "property_stores"]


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


def modifier_input_values(mod):
    """{key: value} of every input a Geometry Nodes modifier stores (with the
    attribute toggles and names of its field inputs)."""
    inputs = _modifier_inputs(mod)
    if inputs is None:
        return {key: mod[key] for key in mod.keys()}
    return {key: getattr(getattr(inputs, key, None), "value", None) for key in inputs.keys()}


def modifier_input_path(mod, identifier):
    """The RNA path of a Geometry Nodes modifier's input from its object (to
    keyframe or drive it)."""
    base = f'modifiers["{mod.name}"]'
    if _modifier_inputs(mod) is not None:
        return f"{base}.properties.inputs.{identifier}.value"
    return f'{base}["{identifier}"]'


def menu_value(mod, index, name):
    """What a Geometry Nodes modifier's menu input stores for its item ``index``
    called ``name``: the item's name (5.1+) or its identifier (older, where the
    carrier numbers its items in order)."""
    return name if _modifier_inputs(mod) is not None else index


def property_stores(id_block):
    """Where an ID keeps add-on (``bpy.props``) data: Blender 5.0+ keeps it in
    its system properties, apart from the user's custom properties; older
    versions among them.  Both are returned where they differ (a file of an
    older version can hold it in either)."""
    system = getattr(id_block, "bl_system_properties_get", None)
    stores = [id_block]
    if system is not None:
        found = system()
        if found is not None:
            stores.insert(0, found)
    return stores
