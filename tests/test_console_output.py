"""What the console scripts print and accept: one naming of the gain table, a run given by its
model file."""

from microrobot_experiments.training import evaluate, test_model, train


def test_test_takes_the_model_file_and_names_the_numbers_as_evaluate(capsys, tmp_path):
    run = train.main(
        train.Args(runs_dir=str(tmp_path), case="II", n_memory=2, smoke=True, progress=False)
    )
    capsys.readouterr()
    model = str(run / "model.zip")
    assert test_model.cli_main(["--run", model, "--n-tests", "2"]) == 0
    tested = capsys.readouterr().out.splitlines()
    assert evaluate.cli_main(["--model", model, "--n-tests", "2"]) == 0
    evaluated = capsys.readouterr().out.splitlines()
    header = ["strategy", "mean", "gain", "s.e.", "median", "frac>0"]
    assert tested[1].split() == evaluated[0].split() == header
    # the same model on the same starts: the same numbers under the same names
    drl = next(line for line in tested if line.split()[0] == "drl").split()[1:]
    assert next(line for line in evaluated if line.split()[0] == run.name).split()[1:] == drl
