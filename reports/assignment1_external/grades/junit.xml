<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="assignment1_external" tests="4" failures="0" errors="0" skipped="0">
  <testsuite name="q_learning.py" tests="2" failures="0" errors="0" skipped="0">
    <properties>
      <property name="points" value="2"/>
      <property name="max_points" value="2"/>
    </properties>
    <testcase name="every agent learns to reach the goal at learning rate 0.2" classname="assignment1_external.q_learning.py"/>
    <testcase name="every agent&apos;s greedy policy reaches the goal in at least 80% of repetitions at learning rate 0.2" classname="assignment1_external.q_learning.py"/>
  </testsuite>
  <testsuite name="sarsa.py" tests="2" failures="0" errors="0" skipped="0">
    <properties>
      <property name="points" value="2"/>
      <property name="max_points" value="2"/>
    </properties>
    <testcase name="every agent learns to reach the goal at learning rate 0.2" classname="assignment1_external.sarsa.py"/>
    <testcase name="every agent&apos;s greedy policy reaches the goal in at least 80% of repetitions at learning rate 0.2" classname="assignment1_external.sarsa.py"/>
  </testsuite>
</testsuites>
