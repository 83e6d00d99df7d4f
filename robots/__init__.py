"""Robot descriptions that ship with limmt; installed as the ``limmt.robots`` package (see ``limmt.robot.spec``)."""
