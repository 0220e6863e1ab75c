"""The scenario example in the README is a valid scenario a newcomer can copy."""
import re
import textwrap
from pathlib import Path

from follower_core.sim import World, load_scenario

README = Path(__file__).resolve().parents[2] / 'README.md'


def test_readme_scenario_example_loads_and_runs(tmp_path: Path) -> None:
    text = README.read_text(encoding='utf-8')
    block = re.search(r'```yaml\n(.*?name: my_corridor.*?)```', text, flags=re.DOTALL)
    assert block, 'the README lost its scenario example'
    path = tmp_path / 'my_corridor.yaml'
    path.write_text(textwrap.dedent(block.group(1)))
    scenario = load_scenario(path)
    assert scenario.name == 'my_corridor' and len(scenario.obstacles) == 3
    world = World(scenario)
    for _ in range(10):
        world.step(0.01)
    assert world.render_camera().shape == (240, 320, 3)
