"""Checks of compare/gallery.py's film shrinking and asset check (no renderer
needed): python3 -m pytest compare/test_gallery.py"""
from pathlib import Path

from compare.gallery import blocker_of, missing_assets, shrink_film

SCENE = """<scene version="3.0.0">
    <default name="resy" value="720"/>
    <!-- <film type="hdrfilm"><integer name="width" value="5"/></film> -->
    <sensor type="perspective">
        <film type="hdrfilm">
            <integer value="1280" name="width"/>
            <integer name="height" value="$resy"/>
        </film>
    </sensor>
    <shape type="obj"><string name="filename" value="meshes/a.obj"/></shape>
    <include filename="parts/more.xml"/>
</scene>
"""


def test_shrink_film_literal_and_variable(tmp_path):
    scene = tmp_path / "s.xml"
    scene.write_text(SCENE)
    defines, copy = shrink_film(scene, {"spp": "4"}, 96)
    # 1280 x 720 -> 96 x 54: the literal width in a copy beside the file, the
    # height through its $resy default; the comment's film is left alone.
    assert defines == {"spp": "4", "resy": "54"}
    assert copy.parent == tmp_path and copy != scene
    text = copy.read_text()
    assert '<integer value="96" name="width"/>' in text
    assert '<integer name="height" value="$resy"/>' in text
    assert '<integer name="width" value="5"/>' in text
    assert scene.read_text() == SCENE


def test_shrink_film_leaves_small_films_and_fills_defaults(tmp_path):
    small = tmp_path / "small.xml"
    small.write_text('<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">'
                     '<integer name="width" value="64"/><integer name="height" value="48"/></film></sensor></scene>')
    assert shrink_film(small, {}, 96) == ({}, small)
    # No size given: Mitsuba's default 768 x 576 film, shrunk to 96 x 72.
    bare = tmp_path / "bare.xml"
    bare.write_text('<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">'
                    '<rfilter type="box"/></film></sensor></scene>')
    defines, copy = shrink_film(bare, {}, 96)
    text = copy.read_text()
    assert '<integer name="width" value="96"/>' in text and '<integer name="height" value="72"/>' in text


def test_missing_assets_follows_includes(tmp_path):
    scene = tmp_path / "s.xml"
    scene.write_text(SCENE)
    assert missing_assets(scene, {}) == ["meshes/a.obj", "parts/more.xml"]
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "a.obj").write_text("")
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "more.xml").write_text(
        '<scene version="3.0.0"><bsdf type="diffuse"><texture type="bitmap">'
        '<string name="filename" value="tex/$t.png"/></texture></bsdf></scene>')
    assert missing_assets(scene, {"t": "wood"}) == ["tex/wood.png"]
    (tmp_path / "tex").mkdir()
    (tmp_path / "tex" / "wood.png").write_text("")
    assert missing_assets(scene, {"t": "wood"}) == []


def test_shrink_film_of_an_included_file_through_its_variables(tmp_path):
    (tmp_path / "fragments").mkdir()
    (tmp_path / "fragments" / "base.xml").write_text(
        '<scene version="2.0.0"><default name="res" value="256"/><sensor type="perspective">'
        '<film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/>'
        '</film></sensor></scene>')
    scene = tmp_path / "cbox.xml"
    scene.write_text('<scene version="2.0.0"><include filename="fragments/base.xml"/></scene>')
    assert shrink_film(scene, {}, 96) == ({"res": "96"}, scene)
    # A literal size in an included file cannot be changed without copying it: left alone.
    (tmp_path / "fragments" / "base.xml").write_text(
        '<scene version="2.0.0"><sensor type="perspective"><film type="hdrfilm">'
        '<integer name="width" value="512"/></film></sensor></scene>')
    assert shrink_film(scene, {}, 96) == ({}, scene)


def test_missing_assets_searches_the_path_folders(tmp_path):
    # Mitsuba's gallery and test scenes name their meshes relative to a
    # <path value="../../common"/> folder.
    (tmp_path / "common" / "meshes").mkdir(parents=True)
    (tmp_path / "common" / "meshes" / "sphere.obj").write_text("")
    (tmp_path / "docs" / "scenes").mkdir(parents=True)
    scene = tmp_path / "docs" / "scenes" / "s.xml"
    scene.write_text('<scene version="3.0.0"><path value="../../common"/>'
                     '<shape type="obj"><string name="filename" value="meshes/sphere.obj"/></shape>'
                     '<shape type="obj"><string name="filename" value="meshes/cube.obj"/></shape></scene>')
    assert missing_assets(scene, {}) == ["meshes/cube.obj"]


def test_blockers_name_the_plugin():
    assert blocker_of("error: a.xml:3:4: <integrator type=\"stokes\">: unsupported integrator; supported: path") \
        == 'integrator type="stokes"'
    assert blocker_of("error: a.xml:3:4: <sampler type=\"halton\">: unsupported sampler; supported: independent") \
        == 'sampler type="halton"'
    assert blocker_of("error: a.xml:1:2: <spectrum name=\"radiance\" type=\"d65\">: unsupported spectrum plugin 'd65'") \
        == 'spectrum type="d65"'
    assert blocker_of("error: a.xml:1:2: <bsdf type=\"hair\">: unsupported BSDF type; supported: diffuse") == 'bsdf type="hair"'
