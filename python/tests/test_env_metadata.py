"""The exported policy's robot identity comes from the env's robot, not always the SCR3."""

from __future__ import annotations

import pytest

import m2acd
from m2acd.agents.loop import TrainConfig, env_metadata, make_vec_env, train
from m2acd.export import PolicyError, load_policy, urdf_sha256

KIN = "m2acd/SCR3ReachKinematic-v0"


@pytest.mark.parametrize("robot", ["scr3", "panda"])
def test_env_metadata_hashes_the_envs_robot(robot):
    expected = getattr(m2acd.Robot, robot)()
    env = make_vec_env(KIN, 2, {"robot": robot})
    try:
        for em in (env_metadata(KIN, {"robot": robot}, 26, env), env_metadata(KIN, {"robot": robot}, 26)):
            assert em["urdf_sha256"] == urdf_sha256(expected.urdf_xml)
            assert em["robot"] == expected.name
    finally:
        env.close()
    assert urdf_sha256(m2acd.Robot.panda().urdf_xml) != urdf_sha256(m2acd.Robot.scr3().urdf_xml)


def test_a_panda_policy_is_refused_for_the_scr3(tmp_path):
    cfg = TrainConfig(algo="td3", total_steps=200, num_envs=2, env_id=KIN, env_kwargs={"robot": "panda"},
                      eval_interval=0, eval_episodes=2, eval_num_envs=2, checkpoint_interval=10**9,
                      tensorboard=False)
    res = train(cfg, tmp_path / "panda", progress=False)
    scr3, panda = m2acd.Robot.scr3(), m2acd.Robot.panda()
    pol = load_policy(res.policy_dir, robot=panda.name, urdf_sha256=urdf_sha256(panda.urdf_xml))
    assert pol.meta["urdf_sha256"] == urdf_sha256(panda.urdf_xml) and pol.meta["robot"] == panda.name
    with pytest.raises(PolicyError, match="URDF"):
        load_policy(res.policy_dir, urdf_sha256=urdf_sha256(scr3.urdf_xml))
