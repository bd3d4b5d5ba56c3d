from walkctl.cli import app

app(prog_name="walkctl")
