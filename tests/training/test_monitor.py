import csv

from dasmr.training.monitor import CSV_FIELDS, Episode, EpisodeLog, append_row, last_row


def read(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_rows_every_n_episodes_over_a_sliding_window(tmp_path):
    log = EpisodeLog(tmp_path / "p.csv", window=4, every=2)
    outcomes = [True, False, True, True, False, False]
    for i, ok in enumerate(outcomes):
        log.add(
            Episode(reward=float(i), length=10, success=ok, collided=not ok, left_workspace=False),
            steps=10 * (i + 1),
            wall_time_s=float(i),
        )
    rows = read(tmp_path / "p.csv")
    assert [int(r["steps"]) for r in rows] == [20, 40, 60]
    assert float(rows[0]["success_rate"]) == 0.5
    assert float(rows[2]["success_rate"]) == 0.5  # window of 4: T, T, F, F
    assert float(rows[2]["mean_reward"]) == (2 + 3 + 4 + 5) / 4
    assert float(rows[2]["collision_rate"]) == 0.5


def test_restore_drops_rows_after_the_checkpoint(tmp_path):
    log = EpisodeLog(tmp_path / "p.csv", window=3, every=1)
    for i in range(5):
        log.add(Episode(1.0, 5, True, False, False), steps=5 * (i + 1), wall_time_s=1.0)
        if i == 2:
            state = log.state(wall_time_s=7.0)
    again = EpisodeLog(tmp_path / "p.csv", window=3, every=1)
    again.restore(state, step=15)
    assert [int(r["steps"]) for r in read(tmp_path / "p.csv")] == [5, 10, 15]
    again.add(Episode(0.0, 5, False, False, False), steps=20, wall_time_s=1.0)
    rows = read(tmp_path / "p.csv")
    assert [int(r["episodes"]) for r in rows] == [1, 2, 3, 4]
    assert float(rows[-1]["wall_time_s"]) == 8.0


def test_last_row_is_the_newest_complete_one(tmp_path):
    path = tmp_path / "p.csv"
    assert last_row(path) is None
    row = dict.fromkeys(CSV_FIELDS, "1")
    append_row(path, CSV_FIELDS, row)
    append_row(path, CSV_FIELDS, {**row, "steps": "20", "success_rate": "0.5"})
    newest = last_row(path)
    assert newest is not None and newest["steps"] == "20" and newest["success_rate"] == "0.5"
    with open(path, "a") as handle:
        handle.write("30,4,")  # a row the training process is still writing
    assert last_row(path) is None
    path.write_text(",".join(CSV_FIELDS) + "\n")  # a header and no row yet
    assert last_row(path) is None
