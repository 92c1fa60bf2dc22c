# SPDX-License-Identifier: GPL-3.0-or-later
"""Panels and menus: ``menus.py`` (menu entries), ``modifier_panel.py`` (the
Modifiers tab). This module only registers them."""

import bpy

from . import menus, modifier_panel

classes = menus.classes + modifier_panel.classes


def register() -> None:
    for cls in classes:
        bpy.utils.register_class(cls)
    for menu, draw in menus.menu_entries:
        menu.append(draw)


def unregister() -> None:
    for menu, draw in reversed(menus.menu_entries):
        menu.remove(draw)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
