"""``armctl animate``: the arm drawn from its kinematics, in real time, in GIF, MP4 and HTML."""
import re

import casadi as ca
import numpy as np
import pytest
from PIL import Image

from armctl.base.tape import tape_of
from sim.animate import main
from sim.animation import writers
from sim.animation.scene import ArmScene, chain_at, frame_times
from sim.animation.writers import plan_animation
from sim.compare import main as compare
from sim.core.model import load_model
from sim.core.saved_runs import read_trajectory

SHORT = ["--duration", "0.5", "--dt", "1e-3", "--no-plots"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    assert compare([*SHORT, "--out", str(out), "--quiet"]) == 0
    return out / "trajectories"


def _gif(path):
    image = Image.open(path)
    durations = []
    for k in range(image.n_frames):
        image.seek(k)
        durations.append(image.info["duration"])
    return image.n_frames, image.size, durations


def test_trajectory_file_says_which_model_it_ran_on(runs):
    run = read_trajectory(runs / "II_lqrt.npz")
    model = load_model("arm2")
    assert (run.case, run.controller, run.reading, run.model) == ("II", "lqrt", "paper", "arm2")
    assert run.parameter_names == tuple(model.parameter_names)
    np.testing.assert_array_equal(run.p, model.p)
    q = run.q[123]
    np.testing.assert_array_equal(np.asarray(run.points(q, run.p)), model.points(q))


def test_frame_times_are_real_time_by_default():
    times = frame_times(0.5, fps=20, speed=1)
    np.testing.assert_allclose(times, np.arange(11) * 0.05)
    np.testing.assert_allclose(frame_times(0.5, fps=20, speed=0.5), np.arange(21) * 0.025)
    assert frame_times(0.49, fps=20, speed=1)[-1] == pytest.approx(0.45)


def test_chain_follows_the_samples_and_holds_after_the_end(runs):
    run = read_trajectory(runs / "I_ismc.npz")
    model = load_model("arm2")
    at = chain_at(run, np.array([run.t[0], run.t[250], run.t[-1] + 1.0]), run.q)
    np.testing.assert_allclose(at[1], model.points(run.q[250]), atol=1e-14)
    np.testing.assert_allclose(at[2], model.points(run.q[-1]), atol=1e-14)  # held
    midway = chain_at(run, np.array([(run.t[10] + run.t[11]) / 2]), run.q)[0]
    np.testing.assert_allclose(midway, model.points((run.q[10] + run.q[11]) / 2), atol=1e-14)


def test_ghost_is_the_reference_pose(runs):
    run = read_trajectory(runs / "III_oismc.npz")
    scene = ArmScene([run], frame_times(0.5, 20, 1))
    try:
        assert scene.planar
        np.testing.assert_allclose(scene.ghosts[0][4], load_model("arm2").points(run.q_ref[200]),
                                   atol=1e-14)
    finally:
        scene.close()


def test_gif_plays_in_real_time(runs, tmp_path, capsys):
    out = tmp_path / "arm.gif"
    assert main([str(runs / "I_ismc.npz"), "--out", str(out), "--quiet"]) == 0
    frames, size, durations = _gif(out)
    assert frames == 11 and size == (320, 352)
    assert set(durations) == {50}  # 11 frames x 50 ms for 0.5 s simulated
    assert "11 frames at 20 frames/s" in capsys.readouterr().out


def test_gif_keeps_real_time_when_the_delay_rounds(runs, tmp_path, capsys):
    out = tmp_path / "arm.gif"
    assert main([str(runs / "I_ismc.npz"), "--out", str(out), "--fps", "30", "--quiet"]) == 0
    frames, _, durations = _gif(out)
    assert set(durations) == {30} and frames == 17  # t_k = 0.03 k s up to 0.48 s
    assert "plays as 33.33 frames/s" in capsys.readouterr().out


def test_runs_side_by_side_and_speed(runs, tmp_path):
    out = tmp_path / "three.gif"
    files = [str(runs / f"I_{c}.npz") for c in ("ismc", "oismc", "lqrt")]
    assert main([*files, "--out", str(out), "--speed", "0.5", "--quiet"]) == 0
    frames, size, _ = _gif(out)
    assert size == (960, 352) and frames == 21


def test_mp4_through_ffmpeg(runs, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "arm.mp4"
    assert main([str(runs / "II_ismc.npz"), "--out", str(out), "--quiet"]) == 0
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 11 and seconds == pytest.approx(0.55, abs=0.01)


def test_html_player_is_self_contained(runs, tmp_path):
    out = tmp_path / "arm.html"
    assert main([str(runs / "I_lqrt.npz"), str(runs / "I_ismc.npz"), "--out", str(out),
                 "--quiet"]) == 0
    text = out.read_text()
    assert text.count("data:image/png;base64,") == 11
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:)?//", text)
    assert "http://" not in text and "https://" not in text
    assert "const fps = 20.0;" in text


def _spatial_run(path):
    """A yaw-pitch-pitch arm on a 0.3 m column, written in the documented file layout."""
    q, p = ca.SX.sym("q", 3), ca.SX.sym("p", 2)
    heading = ca.vertcat(ca.cos(q[0]), ca.sin(q[0]))
    elbow = ca.vertcat(p[0] * ca.cos(q[1]) * heading, 0.3 + p[0] * ca.sin(q[1]))
    tip = elbow + ca.vertcat(p[1] * ca.cos(q[1] + q[2]) * heading, p[1] * ca.sin(q[1] + q[2]))
    points = ca.Function("points", [q, p], [ca.horzcat(ca.DM.zeros(3), ca.DM([0, 0, 0.3]), elbow, tip)])
    t = np.linspace(0, 1, 101)
    angles = np.column_stack([t, 0.5 * t, -t])
    np.savez(path, t=t, q=angles, dq=np.gradient(angles, axis=0), q_ref=np.ones_like(angles),
             u=np.zeros((100, 3)), p=np.array([0.4, 0.3]), parameter_names=np.array(["a", "b"]),
             **{f"points.{k}": v for k, v in tape_of(points).items()},
             case=np.str_("I"), controller=np.str_("ismc"), variant=np.str_("paper"),
             model=np.str_("spatial3"))


def test_spatial_arm_is_drawn_in_3d(tmp_path):
    _spatial_run(tmp_path / "spatial.npz")
    run = read_trajectory(tmp_path / "spatial.npz")
    scene = ArmScene([run], frame_times(1.0, 10, 1))
    try:
        assert not scene.planar
        np.testing.assert_allclose(scene.arms[0][0][:, 1], [0, 0, 0.3])
    finally:
        scene.close()
    out = tmp_path / "spatial.gif"
    assert main([str(tmp_path / "spatial.npz"), "--out", str(out), "--fps", "10", "--quiet"]) == 0
    image = Image.open(out)
    first = np.asarray(image.convert("RGB"))
    image.seek(image.n_frames - 1)
    assert image.n_frames == 11 and np.any(np.asarray(image.convert("RGB")) != first)


def _frames_both_ways(scene_runs, times):
    """Every frame drawn with the legends' pixels reused and drawn in full; the number of
    legends the first way drew."""
    fast, full = ArmScene(scene_runs, times), ArmScene(scene_runs, times)
    drawn = []
    draw = fast.fig.draw_artist
    fast.fig.draw_artist = lambda a: (drawn.append(a) if a in fast._legends else None, draw(a))
    try:
        return ([fast.frame(k) for k in range(times.size)],
                [full.frame(k, blit_legends=False) for k in range(times.size)], len(drawn))
    finally:
        fast.close()
        full.close()


def test_frames_reusing_the_legends_equal_frames_drawn_in_full(runs):
    """Case I side by side, slowed down (trails sweep under the legends): bit for bit the
    frames of drawing everything, with most legends not drawn again."""
    scene_runs = [read_trajectory(runs / f"I_{c}.npz") for c in ("ismc", "oismc", "lqrt")]
    times = frame_times(0.5, fps=20, speed=0.25)
    fast, full, drawn = _frames_both_ways(scene_runs, times)
    assert len(fast) == 41 and all(np.array_equal(a, b) for a, b in zip(fast, full))
    assert drawn < 3 * len(fast) / 2


def test_3d_frames_reusing_the_legends_equal_frames_drawn_in_full(tmp_path):
    _spatial_run(tmp_path / "spatial.npz")
    fast, full, _ = _frames_both_ways([read_trajectory(tmp_path / "spatial.npz")],
                                      frame_times(1.0, 10, 1))
    assert all(np.array_equal(a, b) for a, b in zip(fast, full))


def test_frame_budget_is_checked_before_drawing(runs):
    run = read_trajectory(runs / "I_ismc.npz")
    with pytest.raises(ValueError, match="raise --speed, lower --fps or write an .mp4"):
        plan_animation([run], "long.gif", fps=20, speed=1e-5)
    assert plan_animation([run], "long.mp4", fps=20, speed=1e-3).frames == 10_001  # streams


@pytest.mark.parametrize("args, needle", [
    (["missing.npz"], "argument RUN.npz: missing.npz: not a trajectory file"),
    (["results.json"], "not a trajectory file"),
    (["old.npz"], "missing ['p', 'parameter_names', 'case'"),
    (["I_ismc.npz", "--fps", "0"], "--fps must be finite and > 0, got '0'"),
    (["I_ismc.npz", "--speed", "-1"], "--speed must be finite and > 0"),
    (["I_ismc.npz", "--out", "arm.avi"], "argument --out arm.avi: the file must end in .gif, .mp4 or .html"),
    (["I_ismc.npz", "--speed", "1e-6"], "argument --fps/--speed: 10000001 frames"),
    (["I_ismc.npz", "--out", "arm.mp4", "no-ffmpeg"], "an MP4 needs ffmpeg: pip install 'armctl[mp4]'"),
])
def test_bad_input_exits_2_with_one_line(runs, tmp_path, monkeypatch, capsys, args, needle):
    np.savez(tmp_path / "old.npz", t=np.zeros(2), q=np.zeros((2, 2)), q_ref=np.zeros((2, 2)))
    (tmp_path / "results.json").write_text("{}")
    (tmp_path / "I_ismc.npz").write_bytes((runs / "I_ismc.npz").read_bytes())
    if "no-ffmpeg" in args:
        args = args[:-1]
        monkeypatch.setattr(writers, "find_ffmpeg", lambda: None)
    if "--out" not in args:
        args = [*args, "--out", "arm.gif"]
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main([*args, "--quiet"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert needle in err[-1] and err[-1].startswith("python -m sim.animate: error: ")
    assert not list(tmp_path.glob("arm.*"))


def _diverged_pair(folder):
    """A complete spatial run beside one that diverged at 0.0008 s (issue 24's Kinova)."""
    _spatial_run(folder / "whole.npz")
    whole = dict(np.load(folder / "whole.npz"))
    early = {**whole, "t": whole["t"][:2] * 0.0008 / whole["t"][1], "q": whole["q"][:2],
             "dq": whole["dq"][:2], "q_ref": whole["q_ref"][:2], "u": whole["u"][:1],
             "controller": np.str_("lqrt"), "diverged_at": np.float64(0.0008)}
    np.savez(folder / "early.npz", **early)
    return folder / "whole.npz", folder / "early.npz"


def test_a_diverged_run_says_when_to_the_digits_it_needs(tmp_path):
    """Issue 24: "run ended at 0.00 s" for a run that diverged at 0.0008 s, printed over the
    y ticks of a 3-D panel whose z label was cut off."""
    from sim.animation.scene import end_note

    whole, early = map(read_trajectory, _diverged_pair(tmp_path))
    assert early.diverged_at == 0.0008 and whole.diverged_at is None
    assert end_note(early) == "diverged at 0.0008 s"
    assert end_note(whole) == "run ended at 1.00 s"
    scene = ArmScene([whole, early], frame_times(1.0, 10, 1))
    try:
        scene.frame(5)
        renderer = scene.fig.canvas.get_renderer()
        note = scene.panels[1].ended
        assert note.get_text() == "diverged at 0.0008 s"
        box = note.get_window_extent(renderer)
        figure = scene.fig.bbox
        for ax in scene.fig.axes:
            for label in [*ax.get_yticklabels(), *ax.get_xticklabels(), *ax.get_zticklabels()]:
                if label.get_text():
                    assert not box.overlaps(label.get_window_extent(renderer)), label.get_text()
            z = ax.zaxis.label.get_window_extent(renderer)  # the z label inside the figure
            assert figure.x0 <= z.x0 and z.x1 <= figure.x1, (z, figure)
    finally:
        scene.close()


def test_animate_says_on_stderr_that_a_run_diverged(tmp_path, capsys):
    whole, early = _diverged_pair(tmp_path)
    assert main([str(whole), str(early), "--out", str(tmp_path / "arm.gif"), "--fps", "10",
                 "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["armctl: LQRT case I diverged at 0.0008 s: drawn up to there, then held"]


def test_a_study_s_diverged_run_file_says_when(tmp_path):
    out = tmp_path / "div"
    assert compare(["--dt", "0.01", "--duration", "0.5", "--case", "I", "--controller", "lqrt",
                    "ismc", "--no-plots", "--quiet", "--force", "--out", str(out)]) == 0
    lqrt, ismc = (read_trajectory(out / "trajectories" / f"I_{c}.npz") for c in ("lqrt", "ismc"))
    assert lqrt.diverged_at == pytest.approx(lqrt.t[-1]) and ismc.diverged_at is None
    with np.load(out / "trajectories" / "I_ismc.npz") as f:
        assert "diverged_at" not in f.files  # a completed run's file is as before
