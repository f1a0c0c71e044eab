"""The Ray driver (distributed/ray_render.py) on a local Ray instance with 2
workers: the Cornell box (32×32, 16 spp) in 4 chunks merges into the image of
one `penumbra render` bit for bit, also when a task's worker dies once and is
retried, and when the binary and scene are shipped in Ray's runtime_env; a
time budget writes the samples done; a sequence (--frames) gets a task per
frame and part, and each merged frame equals the one-machine sequence's.

Run from the checkout's root: python3 -m pytest tests/python/test_ray_render.py
(needs a penumbra binary, see compare.common.penumbra_binary, and
ray==2.61.0 from distributed/requirements.txt; .ci/run has both).
"""

import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import ray

from compare.common import REPO, PenumbraNotFound, penumbra_binary
from distributed import ray_render

SCENE = REPO / "scenes" / "cornell-box.xml"
COMMON = ["-D", "res=32", "--seed", "5"]
SPP, CHUNK = 16, 4


def penumbra(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(RayRender.binary), *args], capture_output=True, text=True)


def relmse(image: Path, reference: Path) -> float:
    compared = penumbra("compare", str(image), str(reference))
    assert compared.returncode == 0, compared.stderr
    return float(compared.stdout.split("relMSE")[1].split()[0])


class RayRender(unittest.TestCase):
    binary = None  # the penumbra binary, found by setUpClass

    @classmethod
    def setUpClass(cls):
        try:
            cls.binary = penumbra_binary()
        except PenumbraNotFound as missing:
            raise unittest.SkipTest(str(missing))
        cls.dir = tempfile.TemporaryDirectory(prefix="penumbra-ray-test-")
        cls.tmp = Path(cls.dir.name)
        cls.single = cls.tmp / "single.exr"
        rendered = penumbra("render", str(SCENE), *COMMON, "--spp", str(SPP), "-o", str(cls.single), "--quiet")
        assert rendered.returncode == 0, rendered.stderr
        ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)

    @classmethod
    def tearDownClass(cls):
        ray.shutdown()
        cls.dir.cleanup()

    def assert_identical_to_single(self, image: Path):
        compared = penumbra("compare", str(image), str(self.single), "--expect-identical")
        self.assertEqual(compared.returncode, 0, compared.stdout + compared.stderr)
        self.assertIn("identical   yes, bit for bit", compared.stdout)

    def drive(self, name: str, *extra: str) -> dict:
        out = self.tmp / f"{name}.exr"
        summary = ray_render.main([str(SCENE), "--spp", str(SPP), "--chunk", str(CHUNK), *COMMON, "-o", str(out),
                                   "--penumbra", str(self.binary), "--quiet", *extra])
        self.assertIsNone(summary["failure"])
        return summary

    def test_four_chunks_merge_into_the_single_render(self):
        summary = self.drive("four")
        self.assertEqual((summary["chunks"], summary["chunks_rendered"], summary["workers"]), (4, 4, 2))
        self.assertTrue(summary["complete"])
        self.assertEqual(summary["retries"], 0)
        self.assert_identical_to_single(Path(summary["output"]))

    def test_a_task_that_fails_once_is_retried_and_the_image_is_still_equal(self):
        summary = self.drive("retried", "--fail-once", "2")
        self.assertEqual(summary["retries"], 1, "the chunk whose worker died ran a second time")
        self.assertTrue(summary["complete"])
        self.assert_identical_to_single(Path(summary["output"]))

    def test_a_time_budget_writes_the_samples_done(self):
        out = self.tmp / "budget.exr"
        summary = ray_render.main([str(SCENE), "--spp", "1000000", "--chunk", "20000", *COMMON, "-o", str(out),
                                   "--penumbra", str(self.binary), "--quiet", "--time-budget", "1.5"])
        self.assertFalse(summary["complete"])
        self.assertIsNone(summary["failure"])
        self.assertGreater(summary["samples_done"], 0)
        self.assertLess(summary["samples_done"], 1000000)
        # More samples than the 16-spp render, so closer to a 256-spp reference: a correct estimate.
        reference = self.tmp / "reference.exr"
        rendered = penumbra("render", str(SCENE), "-D", "res=32", "--seed", "99", "--spp", "256", "-o", str(reference),
                            "--quiet")
        self.assertEqual(rendered.returncode, 0, rendered.stderr)
        self.assertLess(relmse(out, reference), 0.5 * relmse(self.single, reference))

    def test_shipped_assets_and_a_retry_as_a_script(self):
        # --ship needs a job-level runtime_env, so the driver runs as a program (python3 -m
        # distributed.ray_render, from the checkout's root) with its own local instance.
        out = self.tmp / "shipped.exr"
        script = subprocess.run(
            [sys.executable, "-m", "distributed.ray_render", str(SCENE), "--spp", str(SPP),
             "--chunk", str(CHUNK), *COMMON, "-o", str(out), "--penumbra", str(self.binary), "--workers", "2",
             "--ship", "--fail-once", "1"],
            capture_output=True, text=True, timeout=300, cwd=REPO)
        self.assertEqual(script.returncode, 0, script.stdout + script.stderr)
        self.assertIn("complete: 16 of 16 spp in 4 tasks, 1 retried attempts", script.stdout)
        self.assertIn("M pixel samples/s", script.stdout)
        self.assert_identical_to_single(out)


    def test_frames_of_a_sequence_are_tasks_and_equal_the_sequence(self):
        scene = REPO / "scenes" / "moving-lights" / "moving.xml"
        common = ["-D", "res=16", "-D", "light_x=-0.5:0.5", "--seed", "5"]
        sequence = self.tmp / "sequence.exr"
        rendered = penumbra("render", str(scene), "--frames", "2", *common, "--spp", "4", "-o", str(sequence), "-q")
        self.assertEqual(rendered.returncode, 0, rendered.stderr)
        out = self.tmp / "frames.exr"
        summary = ray_render.main([str(scene), "--frames", "2", "--spp", "4", "--chunk", "2", *common, "-o", str(out),
                                   "--penumbra", str(self.binary), "--quiet"])
        self.assertIsNone(summary["failure"])
        self.assertEqual((summary["chunks"], summary["chunks_rendered"], summary["complete"]), (4, 4, True))
        for k in range(2):
            name = f"{k:04d}.exr"
            compared = penumbra("compare", str(self.tmp / f"frames.{name}"), str(self.tmp / f"sequence.{name}"),
                                "--expect-identical")
            self.assertEqual(compared.returncode, 0, compared.stdout + compared.stderr)
        self.assertEqual(ray_render.frame_name("a/b.exr", 3, 20000), "a/b.00003.exr")
        self.assertEqual(ray_render.frame_name("b.exr", None, None), "b.exr")
