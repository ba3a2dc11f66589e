<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="box-sorting">
  <!-- task graph box-sorting, revision 4; run it with cip_bt.btcpp.register(factory, graph, robot) -->
  <BehaviorTree ID="box-sorting">
    <Sequence name="s1A">
      <SubTree ID="CipAction" name="track s1A" action="s1A" />
      <Sequence name="ds1">
        <SubTree ID="CipDecide" name="decide ds1" decision="ds1" modality="gripper" chosen="{ds1_chosen}" />
        <Switch2 name="branch of ds1" variable="{ds1_chosen}" case_1="s1B" case_2="s2">
          <Sequence name="s1B">
            <SubTree ID="CipAction" name="track s1B" action="s1B" />
            <AlwaysSuccess name="end after s1B" />
          </Sequence>
          <Sequence name="s2">
            <SubTree ID="CipAction" name="track s2" action="s2" />
            <AlwaysSuccess name="end after s2" />
          </Sequence>
          <CipNoBranch name="ds1 chose no listed branch" />
        </Switch2>
      </Sequence>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="CipAction">
    <CipTrack name="CipTrack" />
  </BehaviorTree>
  <BehaviorTree ID="CipDecide">
    <CipChoose name="CipChoose" />
  </BehaviorTree>
  <TreeNodesModel>
    <SubTree ID="CipAction">
      <input_port name="action" type="std::string">the task graph's action to track under its guard</input_port>
    </SubTree>
    <SubTree ID="CipDecide">
      <input_port name="decision" type="std::string">the task graph's decision state</input_port>
      <input_port name="modality" type="std::string">the modality it compares: pose, wrench or gripper (several joined by +)</input_port>
      <output_port name="chosen" type="std::string">the name of the chosen outgoing action</output_port>
    </SubTree>
    <Action ID="CipTrack">
      <MetadataFields>
        <Metadata description="follows the action's mean, monitored; holds the robot at an anomaly or halt" />
      </MetadataFields>
    </Action>
    <Action ID="CipChoose">
      <MetadataFields>
        <Metadata description="measures and picks the outgoing action nearest on the modality (Eq. 6)" />
      </MetadataFields>
    </Action>
    <Action ID="CipNoBranch">
      <MetadataFields>
        <Metadata description="the choice matched no case of the switch: holds the robot and fails" />
      </MetadataFields>
    </Action>
  </TreeNodesModel>
</root>
