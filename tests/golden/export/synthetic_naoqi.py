#!/usr/bin/env python
# -*- coding: utf-8 -*-
# Exported by the Nao motion workbench: NAOqi names and signs, radians, seconds.
# For the real NAO H25 V5; stabilised on the nao-h25 robot profile; success test: nao-h25 passes, simspark fails.
# Motion: synthetic crouch (51 frames at 50 Hz, 1 s); run: r0001; label: success; algorithm: cma-es (default); fell: no.
# Keys reduced per joint from the 50 Hz trace: 88 keys; max angle error 0.5 deg (achieved 0.4953 deg)
# for angleInterpolationBezier at the 50 Hz sample times. Handles [3, dTime s, dAngle rad] at 1/3 of each interval.
# Every joint's first key is at 1 s: time to reach the start pose.
# Clamped to the real NAO H25 V5 ranges: HeadPitch 2.013 deg, LElbowRoll 2.0 deg, RElbowRoll 2.0 deg.
# RHipYawPitch is one motor with LHipYawPitch on the real robot: both carry the same keys (policy 'left').
# Usage: python THIS_FILE --ip ROBOT_IP [--port 9559] [--simple] [--no-wake-up]
from __future__ import print_function

import argparse
import sys

names, times, keys = [], [], []

names.append("HeadYaw")
times.append([1.0, 2.0])
keys.append([
    [0.0, [3, -0.333333, -0.00592], [3, 0.333333, 0.00592]],
    [0.3, [3, -0.333333, -0.00592], [3, 0.0, 0.0]],
])

names.append("HeadPitch")
times.append([1.0, 1.38, 1.56, 1.82, 2.0])
keys.append([
    [0.0, [3, -0.333333, -0.043362], [3, 0.126667, 0.016478]],
    [0.481431, [3, -0.126667, -0.138784], [3, 0.06, 0.06574]],
    [0.514872, [3, -0.06, 0.0], [3, 0.086667, 0.0]],
    [0.172083, [3, -0.086667, 0.139583], [3, 0.06, -0.096634]],
    [0.0, [3, -0.06, 0.007805], [3, 0.0, 0.0]],
])

names.append("LShoulderPitch")
times.append([1.0, 1.48, 1.82, 2.0])
keys.append([
    [1.4, [3, -0.333333, 0.03942], [3, 0.16, -0.018922]],
    [0.901798, [3, -0.16, 0.028677], [3, 0.113333, -0.020313]],
    [1.243561, [3, -0.113333, -0.165937], [3, 0.06, 0.087849]],
    [1.4, [3, -0.06, -0.007096], [3, 0.0, 0.0]],
])

names.append("LShoulderRoll")
times.append([1.0, 2.0])
keys.append([
    [0.15, [3, -0.333333, -0.003947], [3, 0.333333, 0.003947]],
    [0.35, [3, -0.333333, -0.003947], [3, 0.0, 0.0]],
])

names.append("LElbowYaw")
times.append([1.0, 1.5, 1.9, 2.0])
keys.append([
    [-1.2, [3, -0.333333, -0.031536], [3, 0.166667, 0.015768]],
    [-0.8, [3, -0.166667, 0.0], [3, 0.133333, 0.0]],
    [-1.156454, [3, -0.133333, 0.108367], [3, 0.033333, -0.027092]],
    [-1.2, [3, -0.033333, 0.003154], [3, 0.0, 0.0]],
])

names.append("LElbowRoll")
times.append([1.0, 1.1, 1.48, 1.82, 1.94, 2.0])
keys.append([
    [-0.034907, [3, -0.333333, 0.0], [3, 0.033333, 0.0]],
    [-0.054432, [3, -0.033333, 0.033865], [3, 0.126667, -0.128686]],
    [-0.498202, [3, -0.126667, 0.022703], [3, 0.113333, -0.020313]],
    [-0.156439, [3, -0.113333, -0.165937], [3, 0.04, 0.058566]],
    [-0.034907, [3, -0.04, -0.000785], [3, 0.02, 0.000392]],
    [-0.034907, [3, -0.02, 0.0], [3, 0.0, 0.0]],
])

names.append("LHipYawPitch")
times.append([1.0, 1.7, 2.0])
keys.append([
    [-0.003791, [3, -0.333333, 0.016232], [3, 0.233333, -0.011362]],
    [-0.038769, [3, -0.233333, -0.02495], [3, 0.1, 0.010693]],
    [-0.003791, [3, -0.1, -0.00487], [3, 0.0, 0.0]],
])

names.append("LHipRoll")
times.append([1.0, 1.5, 2.0])
keys.append([
    [0.00599, [3, -0.333333, -0.025616], [3, 0.166667, 0.012808]],
    [0.057243, [3, -0.166667, 0.018838], [3, 0.166667, -0.018838]],
    [0.003108, [3, -0.166667, 0.00667], [3, 0.0, 0.0]],
])

names.append("LHipPitch")
times.append([1.0, 1.22, 1.5, 1.82, 2.0])
keys.append([
    [-0.03393, [3, -0.333333, 0.14521], [3, 0.073333, -0.031946]],
    [-0.249835, [3, -0.073333, 0.098201], [3, 0.093333, -0.124983]],
    [-0.382767, [3, -0.093333, -0.025052], [3, 0.106667, 0.02863]],
    [-0.182952, [3, -0.106667, -0.100084], [3, 0.06, 0.056297]],
    [-0.07293, [3, -0.06, -0.017689], [3, 0.0, 0.0]],
])

names.append("LKneePitch")
times.append([1.0, 1.18, 1.36, 1.62, 1.84, 2.0])
keys.append([
    [-0.029864, [3, -0.333333, -0.300166], [3, 0.06, 0.05403]],
    [0.30332, [3, -0.06, -0.167961], [3, 0.06, 0.167961]],
    [0.68709, [3, -0.06, -0.052704], [3, 0.086667, 0.076128]],
    [0.604421, [3, -0.086667, 0.083413], [3, 0.073333, -0.07058]],
    [0.259025, [3, -0.073333, 0.13098], [3, 0.053333, -0.095258]],
    [0.075858, [3, -0.053333, 0.031445], [3, 0.0, 0.0]],
])

names.append("LAnklePitch")
times.append([1.0, 1.22, 1.5, 1.82, 2.0])
keys.append([
    [-0.03393, [3, -0.333333, 0.14521], [3, 0.073333, -0.031946]],
    [-0.249835, [3, -0.073333, 0.098201], [3, 0.093333, -0.124983]],
    [-0.382767, [3, -0.093333, -0.025052], [3, 0.106667, 0.02863]],
    [-0.182952, [3, -0.106667, -0.100084], [3, 0.06, 0.056297]],
    [-0.07293, [3, -0.06, -0.017689], [3, 0.0, 0.0]],
])

names.append("LAnkleRoll")
times.append([1.0, 1.5, 2.0])
keys.append([
    [-0.00599, [3, -0.333333, 0.025616], [3, 0.166667, -0.012808]],
    [-0.057243, [3, -0.166667, -0.018838], [3, 0.166667, 0.018838]],
    [-0.003108, [3, -0.166667, -0.00667], [3, 0.0, 0.0]],
])

names.append("RHipYawPitch")
times.append([1.0, 1.7, 2.0])
keys.append([
    [-0.003791, [3, -0.333333, 0.016232], [3, 0.233333, -0.011362]],
    [-0.038769, [3, -0.233333, -0.02495], [3, 0.1, 0.010693]],
    [-0.003791, [3, -0.1, -0.00487], [3, 0.0, 0.0]],
])

names.append("RHipRoll")
times.append([1.0, 1.5, 2.0])
keys.append([
    [-0.00599, [3, -0.333333, 0.025616], [3, 0.166667, -0.012808]],
    [-0.057243, [3, -0.166667, -0.018838], [3, 0.166667, 0.018838]],
    [-0.003108, [3, -0.166667, -0.00667], [3, 0.0, 0.0]],
])

names.append("RHipPitch")
times.append([1.0, 1.22, 1.5, 1.82, 2.0])
keys.append([
    [-0.03393, [3, -0.333333, 0.14521], [3, 0.073333, -0.031946]],
    [-0.249835, [3, -0.073333, 0.098201], [3, 0.093333, -0.124983]],
    [-0.382767, [3, -0.093333, -0.025052], [3, 0.106667, 0.02863]],
    [-0.182952, [3, -0.106667, -0.100084], [3, 0.06, 0.056297]],
    [-0.07293, [3, -0.06, -0.017689], [3, 0.0, 0.0]],
])

names.append("RKneePitch")
times.append([1.0, 1.18, 1.36, 1.62, 1.84, 2.0])
keys.append([
    [-0.029864, [3, -0.333333, -0.300166], [3, 0.06, 0.05403]],
    [0.30332, [3, -0.06, -0.167961], [3, 0.06, 0.167961]],
    [0.68709, [3, -0.06, -0.052704], [3, 0.086667, 0.076128]],
    [0.604421, [3, -0.086667, 0.083413], [3, 0.073333, -0.07058]],
    [0.259025, [3, -0.073333, 0.13098], [3, 0.053333, -0.095258]],
    [0.075858, [3, -0.053333, 0.031445], [3, 0.0, 0.0]],
])

names.append("RAnklePitch")
times.append([1.0, 1.22, 1.5, 1.82, 2.0])
keys.append([
    [-0.03393, [3, -0.333333, 0.14521], [3, 0.073333, -0.031946]],
    [-0.249835, [3, -0.073333, 0.098201], [3, 0.093333, -0.124983]],
    [-0.382767, [3, -0.093333, -0.025052], [3, 0.106667, 0.02863]],
    [-0.182952, [3, -0.106667, -0.100084], [3, 0.06, 0.056297]],
    [-0.07293, [3, -0.06, -0.017689], [3, 0.0, 0.0]],
])

names.append("RAnkleRoll")
times.append([1.0, 1.5, 2.0])
keys.append([
    [0.00599, [3, -0.333333, -0.025616], [3, 0.166667, 0.012808]],
    [0.057243, [3, -0.166667, 0.018838], [3, 0.166667, -0.018838]],
    [0.003108, [3, -0.166667, 0.00667], [3, 0.0, 0.0]],
])

names.append("RShoulderPitch")
times.append([1.0, 1.52, 2.0])
keys.append([
    [1.4, [3, -0.333333, 0.01971], [3, 0.173333, -0.010249]],
    [1.150899, [3, -0.173333, -0.015534], [3, 0.16, 0.014339]],
    [1.4, [3, -0.16, -0.009461], [3, 0.0, 0.0]],
])

names.append("RShoulderRoll")
times.append([1.0, 2.0])
keys.append([
    [-0.15, [3, -0.333333, 0.003947], [3, 0.333333, -0.003947]],
    [-0.35, [3, -0.333333, 0.003947], [3, 0.0, 0.0]],
])

names.append("RElbowYaw")
times.append([1.0, 1.5, 1.9, 2.0])
keys.append([
    [1.2, [3, -0.333333, 0.031536], [3, 0.166667, -0.015768]],
    [0.8, [3, -0.166667, 0.0], [3, 0.133333, 0.0]],
    [1.156454, [3, -0.133333, -0.108367], [3, 0.033333, 0.027092]],
    [1.2, [3, -0.033333, -0.003154], [3, 0.0, 0.0]],
])

names.append("RElbowRoll")
times.append([1.0, 1.1, 1.48, 1.82, 1.94, 2.0])
keys.append([
    [0.034907, [3, -0.333333, 0.0], [3, 0.033333, 0.0]],
    [0.054432, [3, -0.033333, -0.033865], [3, 0.126667, 0.128686]],
    [0.498202, [3, -0.126667, -0.022703], [3, 0.113333, 0.020313]],
    [0.156439, [3, -0.113333, 0.165937], [3, 0.04, -0.058566]],
    [0.034907, [3, -0.04, 0.000785], [3, 0.02, -0.000392]],
    [0.034907, [3, -0.02, 0.0], [3, 0.0, 0.0]],
])


def connect(ip, port):
    """ALMotion of the robot: through the qi framework (NAOqi 2.x), else the old naoqi SDK (ALProxy)."""
    try:
        import qi
    except ImportError:
        qi = None
    if qi is not None:
        session = qi.Session()
        session.connect("tcp://{}:{}".format(ip, port))
        return session.service("ALMotion")
    from naoqi import ALProxy
    return ALProxy("ALMotion", ip, port)


def main(argv=None):
    parser = argparse.ArgumentParser(description="Play the exported motion on a NAO.")
    parser.add_argument("--ip", default="127.0.0.1", help="robot address (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=9559, help="NAOqi port (default 9559)")
    parser.add_argument("--simple", action="store_true",
                        help="use angleInterpolation on the key angles (NAOqi smooths; the error bound does not apply)")
    parser.add_argument("--no-wake-up", action="store_true", help="do not call ALMotion.wakeUp() (stiffness) first")
    args = parser.parse_args(argv)
    motion = connect(args.ip, args.port)
    if not args.no_wake_up:
        motion.wakeUp()
    if args.simple:
        angles = [[key[0] for key in joint_keys] for joint_keys in keys]
        motion.angleInterpolation(names, angles, times, True)
    else:
        motion.angleInterpolationBezier(names, times, keys)
    return 0


if __name__ == "__main__":
    sys.exit(main())
