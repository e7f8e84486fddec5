"""``railsim info``: the model's states, parameters, output channels and hash."""

from __future__ import annotations

from railsim.cli.common import (
    load_model,
    print_json,
)


def cmd_info(args) -> int:
    model = load_model(args)
    info = model.info()
    if args.json:
        print_json(info)
        return 0
    print(f"{info['title']}\nmodel {info['name']} from {info['spec']}, hash {info['model_hash'][:16]}")
    print(f"{info['n_states']} states: {', '.join(info['states'])}")
    print(
        f"contact: {info['contact']}; aerodynamic loads: {info['aero']}; "
        f"Jacobian non-zeros: {info['jacobian_nonzeros']}"
    )
    print("parameters:")
    for p in info["parameters"]:
        print(f"  {p['name']:<10} {p['value']:<14.6g} {p['unit']:<8} {p['description']} [{p['source']}]")
    print(f"{len(info['outputs'])} output channels (railsim simulate --outputs):")
    for o in info["outputs"]:
        print(f"  {o['name']:<18} {o['unit']:<6} {o['description']}")
    return 0
