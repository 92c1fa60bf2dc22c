# SPDX-License-Identifier: GPL-3.0-or-later
"""Object > Subdivide (Subdivision Schemes): destructive, one-shot subdivision.

Each selected mesh object's mesh is read into a ``schemes.PolyMesh``,
subdivided by the NumPy core and written into a NEW mesh datablock. The
objects are switched to their new meshes only after every mesh succeeded, so
on any error no object changes and every original mesh stays intact.
"""

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty

from .. import schemes
from .mesh_io import adopt_meshes, mesh_to_polymesh, polymesh_to_mesh, write_custom_normals

# Names whose label is not just the title-cased name.
_SPECIAL_LABELS = {
    "catmull_clark": "Catmull-Clark",
    "doo_sabin": "Doo-Sabin",
    "mid_edge": "Mid-Edge",
    "sqrt3": "\u221a3",
    "sqrt3_interpolating": "Interpolatory \u221a3",
}


def scheme_label(name: str) -> str:
    """UI label for a scheme name: "catmull_clark" -> "Catmull-Clark"."""
    return _SPECIAL_LABELS.get(name, name.replace("_", " ").title())


# Built once at import time: Blender keeps references to the strings of
# static enum items, so they must not be rebuilt on the fly.
SCHEME_ITEMS = tuple(
    (name, scheme_label(name), f"Subdivide with the {scheme_label(name)} scheme")
    for name in schemes.SCHEMES
)

# Blender's UV Smooth menu, with the core's names (schemes.UV_SMOOTH_MODES).
UV_SMOOTH_ITEMS = (
    ("none", "None", "UVs are not smoothed, boundaries are kept sharp"),
    ("preserve_corners", "Keep Corners", "UVs are smoothed, corners on discontinuous "
     "boundary are kept sharp"),
    ("preserve_corners_and_junctions", "Keep Corners, Junctions",
     "UVs are smoothed, corners on discontinuous boundary and junctions of 3 or more "
     "regions are kept sharp"),
    ("preserve_corners_junctions_and_concave", "Keep Corners, Junctions, Concave",
     "UVs are smoothed, corners on discontinuous boundary, junctions of 3 or more "
     "regions and darts and concave corners are kept sharp"),
    ("preserve_boundaries", "Keep Boundaries", "UVs are smoothed, boundaries are kept sharp"),
    ("smooth_all", "All", "UVs and boundaries are smoothed"),
)
assert tuple(item[0] for item in UV_SMOOTH_ITEMS) == tuple(schemes.UV_SMOOTH_MODES)

BOUNDARY_ITEMS = (
    ("edge_only", "All",
     "Smooth boundaries, including corners (Blender's \"All\")"),
    ("edge_and_corner", "Keep Corners",
     "Smooth boundaries, but keep corners sharp (Blender's \"Keep Corners\")"),
)


CONFIRM_FACES = 2_000_000    # invoke asks before making more faces than this
LIMIT_NORMAL_SCHEMES = schemes.LIMIT_SCHEMES   # schemes.LimitEvaluator


class SubdivideProperties:
    """The settings every subdivide operator shares (a mix-in: Blender also
    registers the annotated properties of an operator's base classes)."""

    scheme: EnumProperty(
        name="Scheme",
        description="Subdivision scheme",
        items=SCHEME_ITEMS,
        default="catmull_clark" if "catmull_clark" in schemes.SCHEMES else schemes.SCHEMES[0],
    )
    levels: IntProperty(
        name="Levels",
        description="Number of subdivision steps",
        default=1,
        min=1,
        max=6,
    )
    boundary: EnumProperty(
        name="Boundary Smooth",
        description="Controls how open boundaries are smoothed",
        items=BOUNDARY_ITEMS,
        default="edge_only",
    )
    use_limit_surface: BoolProperty(
        name="Use Limit Surface",
        description="Place vertices on the scheme's limit surface",
        default=False,
    )
    use_creases: BoolProperty(
        name="Use Creases",
        description="Use the mesh's edge and vertex creases",
        default=True,
    )


class OBJECT_OT_subdivision_schemes_subdivide(SubdivideProperties, bpy.types.Operator):
    """Subdivide the selected mesh objects with a subdivision scheme"""

    bl_idname = "object.subdivision_schemes_subdivide"
    bl_label = "Subdivide (Subdivision Schemes)"
    bl_options = {'REGISTER', 'UNDO'}

    use_limit_normals: BoolProperty(
        name="Limit Normals",
        description="Write the limit surface's exact normals as custom normals "
                    "(Catmull-Clark and Loop)",
        default=False,
    )
    uv_smooth: EnumProperty(
        name="UV Smooth",
        description="How UV maps are smoothed (Catmull-Clark, Loop, Butterfly, Kobbelt; "
                    "the other schemes carry UVs linearly)",
        items=UV_SMOOTH_ITEMS,
        default="preserve_boundaries",
    )

    @classmethod
    def poll(cls, context):
        return context.mode == 'OBJECT' and any(
            obj.type == 'MESH' for obj in context.selected_objects
        )

    def invoke(self, context, event):
        """Ask before a heavy result: the face count is predicted first."""
        faces = self.predicted_faces(context)
        if faces > CONFIRM_FACES:
            return context.window_manager.invoke_confirm(
                self, event, title="Subdivide into a heavy mesh?",
                message=f"{scheme_label(self.scheme)} x{self.levels} makes {faces:,} faces",
                confirm_text="Subdivide")
        return self.execute(context)

    def predicted_faces(self, context):
        """Faces the selected meshes will have (refused meshes count 0; execute
        reports them)."""
        total, seen = 0, set()
        for obj in context.selected_objects:
            if obj.type != 'MESH' or obj.data.as_pointer() in seen:
                continue
            seen.add(obj.data.as_pointer())
            try:
                total += schemes.predict_faces(mesh_to_polymesh(obj.data, uv=False,
                                                                attributes=False),
                                               self.scheme, self.levels)
            except schemes.SubdivisionError:
                pass
        return total

    def execute(self, context):
        objects = [obj for obj in context.selected_objects if obj.type == 'MESH']
        # Objects that share a mesh share the result: subdivide each mesh once.
        new_meshes = {}  # old.as_pointer() -> (old mesh, new mesh)
        wm = context.window_manager
        wm.progress_begin(0, max(len(objects), 1))
        try:
            for done, obj in enumerate(objects):
                wm.progress_update(done)
                old = obj.data
                if old.as_pointer() in new_meshes:
                    continue
                pm = mesh_to_polymesh(old, vertex_groups=obj)
                result = schemes.subdivide(pm, self.scheme, self.levels,
                                           boundary=self.boundary,
                                           limit=self.use_limit_surface,
                                           use_creases=self.use_creases,
                                           uv_smooth=self.uv_smooth)
                new = bpy.data.meshes.new(old.name)
                new_meshes[old.as_pointer()] = (old, new)
                polymesh_to_mesh(result, new, vertex_groups=True)
                if self.use_limit_normals and self.scheme in LIMIT_NORMAL_SCHEMES:
                    write_custom_normals(new, schemes.LimitEvaluator(
                        pm, self.scheme, boundary=self.boundary,
                        use_creases=self.use_creases).vertex_normals(self.levels, strict=False))
                if not new.materials:
                    for material in old.materials:
                        new.materials.append(material)
        except schemes.SubdivisionError as err:
            self._discard(new_meshes)
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        except BaseException:
            self._discard(new_meshes)
            raise
        finally:
            wm.progress_end()

        # Every mesh succeeded: swap, then drop the originals nobody uses. The
        # vertex group names live on the mesh, so the new mesh brings its own.
        faces = adopt_meshes([(obj, new_meshes[obj.data.as_pointer()][1]) for obj in objects])
        self.report({'INFO'}, f"{scheme_label(self.scheme)} x{self.levels}: "
                              f"{len(new_meshes)} mesh(es), {faces} faces")
        return {'FINISHED'}

    @staticmethod
    def _discard(new_meshes):
        for _old, new in new_meshes.values():
            bpy.data.meshes.remove(new)
