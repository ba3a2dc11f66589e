<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="box-sorting">
  <!-- task graph box-sorting, revision 4; run it with cip_bt.btcpp.register(factory, graph, robot) -->
  <BehaviorTree ID="box-sorting">
    <Sequence name="s1A">
      <CipTrack.s1A name="track s1A" />
      <Sequence name="ds1">
        <SubTree ID="CipDecide.ds1" name="decide ds1" modality="gripper" chosen="{ds1_chosen}" />
        <Switch2 name="branch of ds1" variable="{ds1_chosen}" case_1="s1B" case_2="s2">
          <Sequence name="s1B">
            <CipTrack.s1B name="track s1B" />
            <AlwaysSuccess name="end after s1B" />
          </Sequence>
          <Sequence name="s2">
            <CipTrack.s2 name="track s2" />
            <AlwaysSuccess name="end after s2" />
          </Sequence>
          <CipNoBranch name="ds1 chose no listed branch" />
        </Switch2>
      </Sequence>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="CipDecide.ds1">
    <CipChoose.ds1 name="decide ds1" />
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="CipChoose.ds1">
      <MetadataFields>
        <Metadata description="measures and picks the branch of ds1 nearest on gripper (Eq. 6)" />
      </MetadataFields>
    </Action>
    <SubTree ID="CipDecide.ds1">
      <input_port name="modality" type="std::string">the modality it compares: pose, wrench or gripper (several joined by +); it must be the task graph's</input_port>
      <output_port name="chosen" type="std::string">the name of the chosen outgoing action</output_port>
    </SubTree>
    <Action ID="CipNoBranch">
      <MetadataFields>
        <Metadata description="the choice matched no case of the switch: holds the robot and fails" />
      </MetadataFields>
    </Action>
    <Action ID="CipTrack.s1A">
      <MetadataFields>
        <Metadata description="tracks s1A (start -&gt; ds1) under its guard; holds at an anomaly" />
      </MetadataFields>
    </Action>
    <Action ID="CipTrack.s1B">
      <MetadataFields>
        <Metadata description="tracks s1B (ds1 -&gt; end) under its guard; holds at an anomaly" />
      </MetadataFields>
    </Action>
    <Action ID="CipTrack.s2">
      <MetadataFields>
        <Metadata description="tracks s2 (ds1 -&gt; end) under its guard; holds at an anomaly" />
      </MetadataFields>
    </Action>
  </TreeNodesModel>
</root>
