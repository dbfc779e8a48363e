<?xml version="1.0" encoding="utf-8"?>
<!-- Exported by the Nao motion workbench. Motion: synthetic crouch (51 frames at 50 Hz); run: r0001; label: success; algorithm: cma-es (default); fell: no. -->
<!-- delta in s, angle in deg; FCP joint indices; SimSpark signs except indices 5, 13, 17, 18, 20 (rlj2, rlj6, raj2, laj3, laj4), which FCP negates. -->
<!-- One slot per 1 frame(s) of 20 ms; the first slot lasts 0.5 s to reach the start pose. -->
<!-- Clamped to the SimSpark ranges: LKneePitch 0.711 deg, RKneePitch 0.711 deg. Faster than the SimSpark cap of 6.1395 rad/s: nothing. -->
<behavior description="synthetic crouch (exported by the Nao motion workbench)" auto_head="0">
    <slot delta="0.5">
        <move id="0" angle="0"/> <move id="1" angle="0"/>
        <move id="2" angle="-0.2172"/> <move id="3" angle="-0.2172"/> <move id="4" angle="0.3432"/> <move id="5" angle="0.3432"/> <move id="6" angle="1.944"/> <move id="7" angle="1.944"/> <move id="8" angle="1"/> <move id="9" angle="1"/> <move id="10" angle="1.944"/> <move id="11" angle="1.944"/> <move id="12" angle="-0.3432"/> <move id="13" angle="-0.3432"/>
        <move id="14" angle="-80.2141"/> <move id="15" angle="-80.2141"/> <move id="16" angle="8.5944"/> <move id="17" angle="8.5944"/> <move id="18" angle="68.7549"/> <move id="19" angle="68.7549"/> <move id="20" angle="0"/> <move id="21" angle="0"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.0204"/> <move id="1" angle="-0.1491"/>
        <move id="2" angle="-0.273"/> <move id="3" angle="-0.273"/> <move id="4" angle="0.4312"/> <move id="5" angle="0.4312"/> <move id="6" angle="2.4432"/> <move id="7" angle="2.4432"/> <move id="8" angle="0.6792"/> <move id="9" angle="0.6792"/> <move id="10" angle="2.4432"/> <move id="11" angle="2.4432"/> <move id="12" angle="-0.4312"/> <move id="13" angle="-0.4312"/>
        <move id="14" angle="-80.0786"/> <move id="15" angle="-80.1463"/> <move id="16" angle="8.6079"/> <move id="17" angle="8.6079"/> <move id="18" angle="68.6465"/> <move id="19" angle="68.6465"/> <move id="20" angle="0.1355"/> <move id="21" angle="0.1355"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.0803"/> <move id="1" angle="-0.5862"/>
        <move id="2" angle="-0.3413"/> <move id="3" angle="-0.3413"/> <move id="4" angle="0.5389"/> <move id="5" angle="0.5389"/> <move id="6" angle="3.054"/> <move id="7" angle="3.054"/> <move id="8" angle="-0.5832"/> <move id="9" angle="-0.5832"/> <move id="10" angle="3.054"/> <move id="11" angle="3.054"/> <move id="12" angle="-0.5389"/> <move id="13" angle="-0.5389"/>
        <move id="14" angle="-79.6812"/> <move id="15" angle="-79.9477"/> <move id="16" angle="8.6479"/> <move id="17" angle="8.6479"/> <move id="18" angle="68.3286"/> <move id="19" angle="68.3286"/> <move id="20" angle="0.5329"/> <move id="21" angle="0.5329"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.1782"/> <move id="1" angle="-1.2933"/>
        <move id="2" angle="-0.4238"/> <move id="3" angle="-0.4238"/> <move id="4" angle="0.6691"/> <move id="5" angle="0.6691"/> <move id="6" angle="3.7921"/> <move id="7" angle="3.7921"/> <move id="8" angle="-2.1092"/> <move id="9" angle="-2.1092"/> <move id="10" angle="3.7921"/> <move id="11" angle="3.7921"/> <move id="12" angle="-0.6691"/> <move id="13" angle="-0.6691"/>
        <move id="14" angle="-79.0383"/> <move id="15" angle="-79.6262"/> <move id="16" angle="8.7132"/> <move id="17" angle="8.7132"/> <move id="18" angle="67.8143"/> <move id="19" angle="67.8143"/> <move id="20" angle="1.1758"/> <move id="21" angle="1.1758"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.3124"/> <move id="1" angle="-2.2495"/>
        <move id="2" angle="-0.5223"/> <move id="3" angle="-0.5223"/> <move id="4" angle="0.8239"/> <move id="5" angle="0.8239"/> <move id="6" angle="4.6715"/> <move id="7" angle="4.6715"/> <move id="8" angle="-3.9269"/> <move id="9" angle="-3.9269"/> <move id="10" angle="4.6715"/> <move id="11" angle="4.6715"/> <move id="12" angle="-0.8239"/> <move id="13" angle="-0.8239"/>
        <move id="14" angle="-78.1691"/> <move id="15" angle="-79.1916"/> <move id="16" angle="8.8026"/> <move id="17" angle="8.8026"/> <move id="18" angle="67.119"/> <move id="19" angle="67.119"/> <move id="20" angle="2.045"/> <move id="21" angle="2.045"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.4813"/> <move id="1" angle="-3.4306"/>
        <move id="2" angle="-0.6375"/> <move id="3" angle="-0.6375"/> <move id="4" angle="1.0051"/> <move id="5" angle="1.0051"/> <move id="6" angle="5.7008"/> <move id="7" angle="5.7008"/> <move id="8" angle="-6.0549"/> <move id="9" angle="-6.0549"/> <move id="10" angle="5.7008"/> <move id="11" angle="5.7008"/> <move id="12" angle="-1.0051"/> <move id="13" angle="-1.0051"/>
        <move id="14" angle="-77.0954"/> <move id="15" angle="-78.6547"/> <move id="16" angle="8.9152"/> <move id="17" angle="8.9152"/> <move id="18" angle="66.26"/> <move id="19" angle="66.26"/> <move id="20" angle="3.1187"/> <move id="21" angle="3.1187"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.6831"/> <move id="1" angle="-4.8107"/>
        <move id="2" angle="-0.7699"/> <move id="3" angle="-0.7699"/> <move id="4" angle="1.2126"/> <move id="5" angle="1.2126"/> <move id="6" angle="6.8815"/> <move id="7" angle="6.8815"/> <move id="8" angle="-8.4957"/> <move id="9" angle="-8.4957"/> <move id="10" angle="6.8815"/> <move id="11" angle="6.8815"/> <move id="12" angle="-1.2126"/> <move id="13" angle="-1.2126"/>
        <move id="14" angle="-75.8408"/> <move id="15" angle="-78.0274"/> <move id="16" angle="9.0498"/> <move id="17" angle="9.0498"/> <move id="18" angle="65.2563"/> <move id="19" angle="65.2563"/> <move id="20" angle="4.3733"/> <move id="21" angle="4.3733"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="0.9164"/> <move id="1" angle="-6.3618"/>
        <move id="2" angle="-0.9183"/> <move id="3" angle="-0.9183"/> <move id="4" angle="1.4448"/> <move id="5" angle="1.4448"/> <move id="6" angle="8.2043"/> <move id="7" angle="8.2043"/> <move id="8" angle="-11.2305"/> <move id="9" angle="-11.2305"/> <move id="10" angle="8.2043"/> <move id="11" angle="8.2043"/> <move id="12" angle="-1.4448"/> <move id="13" angle="-1.4448"/>
        <move id="14" angle="-74.4307"/> <move id="15" angle="-77.3224"/> <move id="16" angle="9.2053"/> <move id="17" angle="9.2053"/> <move id="18" angle="64.1282"/> <move id="19" angle="64.1282"/> <move id="20" angle="5.7834"/> <move id="21" angle="5.7834"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="1.1793"/> <move id="1" angle="-8.0548"/>
        <move id="2" angle="-1.0806"/> <move id="3" angle="-1.0806"/> <move id="4" angle="1.6975"/> <move id="5" angle="1.6975"/> <move id="6" angle="9.6478"/> <move id="7" angle="9.6478"/> <move id="8" angle="-14.215"/> <move id="9" angle="-14.215"/> <move id="10" angle="9.6478"/> <move id="11" angle="9.6478"/> <move id="12" angle="-1.6975"/> <move id="13" angle="-1.6975"/>
        <move id="14" angle="-72.8916"/> <move id="15" angle="-76.5528"/> <move id="16" angle="9.3806"/> <move id="17" angle="9.3806"/> <move id="18" angle="62.8969"/> <move id="19" angle="62.8969"/> <move id="20" angle="7.3225"/> <move id="21" angle="7.3225"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="1.4703"/> <move id="1" angle="-9.8596"/>
        <move id="2" angle="-1.253"/> <move id="3" angle="-1.253"/> <move id="4" angle="1.9646"/> <move id="5" angle="1.9646"/> <move id="6" angle="11.178"/> <move id="7" angle="11.178"/> <move id="8" angle="-17.379"/> <move id="9" angle="-17.379"/> <move id="10" angle="11.178"/> <move id="11" angle="11.178"/> <move id="12" angle="-1.9646"/> <move id="13" angle="-1.9646"/>
        <move id="14" angle="-71.2508"/> <move id="15" angle="-75.7324"/> <move id="16" angle="9.5745"/> <move id="17" angle="9.5745"/> <move id="18" angle="61.5843"/> <move id="19" angle="61.5843"/> <move id="20" angle="8.9633"/> <move id="21" angle="8.9633"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="1.7876"/> <move id="1" angle="-11.7459"/>
        <move id="2" angle="-1.4308"/> <move id="3" angle="-1.4308"/> <move id="4" angle="2.2379"/> <move id="5" angle="2.2379"/> <move id="6" angle="12.7504"/> <move id="7" angle="12.7504"/> <move id="8" angle="-20.6307"/> <move id="9" angle="-20.6307"/> <move id="10" angle="12.7504"/> <move id="11" angle="12.7504"/> <move id="12" angle="-2.2379"/> <move id="13" angle="-2.2379"/>
        <move id="14" angle="-69.536"/> <move id="15" angle="-74.875"/> <move id="16" angle="9.7861"/> <move id="17" angle="9.7861"/> <move id="18" angle="60.2125"/> <move id="19" angle="60.2125"/> <move id="20" angle="10.6781"/> <move id="21" angle="10.6781"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="2.1298"/> <move id="1" angle="-13.683"/>
        <move id="2" angle="-1.6085"/> <move id="3" angle="-1.6085"/> <move id="4" angle="2.508"/> <move id="5" angle="2.508"/> <move id="6" angle="14.3145"/> <move id="7" angle="14.3145"/> <move id="8" angle="-23.8657"/> <move id="9" angle="-23.8657"/> <move id="10" angle="14.3145"/> <move id="11" angle="14.3145"/> <move id="12" angle="-2.508"/> <move id="13" angle="-2.508"/>
        <move id="14" angle="-67.775"/> <move id="15" angle="-73.9945"/> <move id="16" angle="10.0142"/> <move id="17" angle="10.0142"/> <move id="18" angle="58.8036"/> <move id="19" angle="58.8036"/> <move id="20" angle="12.4391"/> <move id="21" angle="12.4391"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="2.495"/> <move id="1" angle="-15.6407"/>
        <move id="2" angle="-1.7806"/> <move id="3" angle="-1.7806"/> <move id="4" angle="2.7655"/> <move id="5" angle="2.7655"/> <move id="6" angle="15.8194"/> <move id="7" angle="15.8194"/> <move id="8" angle="-26.9792"/> <move id="9" angle="-26.9792"/> <move id="10" angle="15.8194"/> <move id="11" angle="15.8194"/> <move id="12" angle="-2.7655"/> <move id="13" angle="-2.7655"/>
        <move id="14" angle="-65.9952"/> <move id="15" angle="-73.1047"/> <move id="16" angle="10.2577"/> <move id="17" angle="10.2577"/> <move id="18" angle="57.3799"/> <move id="19" angle="57.3799"/> <move id="20" angle="14.2189"/> <move id="21" angle="14.2189"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="2.8817"/> <move id="1" angle="-17.5894"/>
        <move id="2" angle="-1.9424"/> <move id="3" angle="-1.9424"/> <move id="4" angle="3.0018"/> <move id="5" angle="3.0018"/> <move id="6" angle="17.2195"/> <move id="7" angle="17.2195"/> <move id="8" angle="-29.8768"/> <move id="9" angle="-29.8768"/> <move id="10" angle="17.2195"/> <move id="11" angle="17.2195"/> <move id="12" angle="-3.0018"/> <move id="13" angle="-3.0018"/>
        <move id="14" angle="-64.2237"/> <move id="15" angle="-72.2189"/> <move id="16" angle="10.5155"/> <move id="17" angle="10.5155"/> <move id="18" angle="55.9627"/> <move id="19" angle="55.9627"/> <move id="20" angle="15.9904"/> <move id="21" angle="15.9904"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="3.2881"/> <move id="1" angle="-19.5003"/>
        <move id="2" angle="-2.09"/> <move id="3" angle="-2.09"/> <move id="4" angle="3.2098"/> <move id="5" angle="3.2098"/> <move id="6" angle="18.4789"/> <move id="7" angle="18.4789"/> <move id="8" angle="-32.4848"/> <move id="9" angle="-32.4848"/> <move id="10" angle="18.4789"/> <move id="11" angle="18.4789"/> <move id="12" angle="-3.2098"/> <move id="13" angle="-3.2098"/>
        <move id="14" angle="-62.4866"/> <move id="15" angle="-71.3503"/> <move id="16" angle="10.7865"/> <move id="17" angle="10.7865"/> <move id="18" angle="54.5729"/> <move id="19" angle="54.5729"/> <move id="20" angle="17.7275"/> <move id="21" angle="17.7275"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="3.7128"/> <move id="1" angle="-21.3459"/>
        <move id="2" angle="-2.2213"/> <move id="3" angle="-2.2213"/> <move id="4" angle="3.3846"/> <move id="5" angle="3.3846"/> <move id="6" angle="19.5734"/> <move id="7" angle="19.5734"/> <move id="8" angle="-34.7534"/> <move id="9" angle="-34.7534"/> <move id="10" angle="19.5734"/> <move id="11" angle="19.5734"/> <move id="12" angle="-3.3846"/> <move id="13" angle="-3.3846"/>
        <move id="14" angle="-60.8087"/> <move id="15" angle="-70.5114"/> <move id="16" angle="11.0695"/> <move id="17" angle="11.0695"/> <move id="18" angle="53.2306"/> <move id="19" angle="53.2306"/> <move id="20" angle="19.4054"/> <move id="21" angle="19.4054"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="4.1539"/> <move id="1" angle="-23.1004"/>
        <move id="2" angle="-2.3351"/> <move id="3" angle="-2.3351"/> <move id="4" angle="3.5233"/> <move id="5" angle="3.5233"/> <move id="6" angle="20.4908"/> <move id="7" angle="20.4908"/> <move id="8" angle="-36.6573"/> <move id="9" angle="-36.6573"/> <move id="10" angle="20.4908"/> <move id="11" angle="20.4908"/> <move id="12" angle="-3.5233"/> <move id="13" angle="-3.5233"/>
        <move id="14" angle="-59.2138"/> <move id="15" angle="-69.7139"/> <move id="16" angle="11.3636"/> <move id="17" angle="11.3636"/> <move id="18" angle="51.9547"/> <move id="19" angle="51.9547"/> <move id="20" angle="21.0003"/> <move id="21" angle="21.0003"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="4.6099"/> <move id="1" angle="-24.7394"/>
        <move id="2" angle="-2.4316"/> <move id="3" angle="-2.4316"/> <move id="4" angle="3.6246"/> <move id="5" angle="3.6246"/> <move id="6" angle="21.2285"/> <move id="7" angle="21.2285"/> <move id="8" angle="-38.1918"/> <move id="9" angle="-38.1918"/> <move id="10" angle="21.2285"/> <move id="11" angle="21.2285"/> <move id="12" angle="-3.6246"/> <move id="13" angle="-3.6246"/>
        <move id="14" angle="-57.7238"/> <move id="15" angle="-68.9689"/> <move id="16" angle="11.6676"/> <move id="17" angle="11.6676"/> <move id="18" angle="50.7627"/> <move id="19" angle="50.7627"/> <move id="20" angle="22.4903"/> <move id="21" angle="22.4903"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="5.0791"/> <move id="1" angle="-26.2406"/>
        <move id="2" angle="-2.5116"/> <move id="3" angle="-2.5116"/> <move id="4" angle="3.6886"/> <move id="5" angle="3.6886"/> <move id="6" angle="21.7915"/> <move id="7" angle="21.7915"/> <move id="8" angle="-39.3673"/> <move id="9" angle="-39.3673"/> <move id="10" angle="21.7915"/> <move id="11" angle="21.7915"/> <move id="12" angle="-3.6886"/> <move id="13" angle="-3.6886"/>
        <move id="14" angle="-56.359"/> <move id="15" angle="-68.2866"/> <move id="16" angle="11.9804"/> <move id="17" angle="11.9804"/> <move id="18" angle="49.6709"/> <move id="19" angle="49.6709"/> <move id="20" angle="23.8551"/> <move id="21" angle="23.8551"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="5.5598"/> <move id="1" angle="-27.584"/>
        <move id="2" angle="-2.5767"/> <move id="3" angle="-2.5767"/> <move id="4" angle="3.7166"/> <move id="5" angle="3.7166"/> <move id="6" angle="22.1897"/> <move id="7" angle="22.1897"/> <move id="8" angle="-40.2049"/> <move id="9" angle="-40.2049"/> <move id="10" angle="22.1897"/> <move id="11" angle="22.1897"/> <move id="12" angle="-3.7166"/> <move id="13" angle="-3.7166"/>
        <move id="14" angle="-55.1378"/> <move id="15" angle="-67.6759"/> <move id="16" angle="12.3009"/> <move id="17" angle="12.3009"/> <move id="18" angle="48.6939"/> <move id="19" angle="48.6939"/> <move id="20" angle="25.0763"/> <move id="21" angle="25.0763"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="6.0504"/> <move id="1" angle="-28.7517"/>
        <move id="2" angle="-2.6283"/> <move id="3" angle="-2.6283"/> <move id="4" angle="3.7102"/> <move id="5" angle="3.7102"/> <move id="6" angle="22.4362"/> <move id="7" angle="22.4362"/> <move id="8" angle="-40.7313"/> <move id="9" angle="-40.7313"/> <move id="10" angle="22.4362"/> <move id="11" angle="22.4362"/> <move id="12" angle="-3.7102"/> <move id="13" angle="-3.7102"/>
        <move id="14" angle="-54.0762"/> <move id="15" angle="-67.1452"/> <move id="16" angle="12.628"/> <move id="17" angle="12.628"/> <move id="18" angle="47.8446"/> <move id="19" angle="47.8446"/> <move id="20" angle="26.1379"/> <move id="21" angle="26.1379"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="6.5493"/> <move id="1" angle="-29.7284"/>
        <move id="2" angle="-2.6681"/> <move id="3" angle="-2.6681"/> <move id="4" angle="3.6722"/> <move id="5" angle="3.6722"/> <move id="6" angle="22.5455"/> <move id="7" angle="22.5455"/> <move id="8" angle="-40.9771"/> <move id="9" angle="-40.9771"/> <move id="10" angle="22.5455"/> <move id="11" angle="22.5455"/> <move id="12" angle="-3.6722"/> <move id="13" angle="-3.6722"/>
        <move id="14" angle="-53.1883"/> <move id="15" angle="-66.7012"/> <move id="16" angle="12.9606"/> <move id="17" angle="12.9606"/> <move id="18" angle="47.1343"/> <move id="19" angle="47.1343"/> <move id="20" angle="27.0258"/> <move id="21" angle="27.0258"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="7.0548"/> <move id="1" angle="-30.5014"/>
        <move id="2" angle="-2.6974"/> <move id="3" angle="-2.6974"/> <move id="4" angle="3.6058"/> <move id="5" angle="3.6058"/> <move id="6" angle="22.5333"/> <move id="7" angle="22.5333"/> <move id="8" angle="-40.9744"/> <move id="9" angle="-40.9744"/> <move id="10" angle="22.5333"/> <move id="11" angle="22.5333"/> <move id="12" angle="-3.6058"/> <move id="13" angle="-3.6058"/>
        <move id="14" angle="-52.4855"/> <move id="15" angle="-66.3498"/> <move id="16" angle="13.2976"/> <move id="17" angle="13.2976"/> <move id="18" angle="46.5721"/> <move id="19" angle="46.5721"/> <move id="20" angle="27.7286"/> <move id="21" angle="27.7286"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="7.5652"/> <move id="1" angle="-31.0608"/>
        <move id="2" angle="-2.7176"/> <move id="3" angle="-2.7176"/> <move id="4" angle="3.5151"/> <move id="5" angle="3.5151"/> <move id="6" angle="22.4158"/> <move id="7" angle="22.4158"/> <move id="8" angle="-40.7568"/> <move id="9" angle="-40.7568"/> <move id="10" angle="22.4158"/> <move id="11" angle="22.4158"/> <move id="12" angle="-3.5151"/> <move id="13" angle="-3.5151"/>
        <move id="14" angle="-51.977"/> <move id="15" angle="-66.0955"/> <move id="16" angle="13.6379"/> <move id="17" angle="13.6379"/> <move id="18" angle="46.1652"/> <move id="19" angle="46.1652"/> <move id="20" angle="28.2371"/> <move id="21" angle="28.2371"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="8.079"/> <move id="1" angle="-31.3994"/>
        <move id="2" angle="-2.7293"/> <move id="3" angle="-2.7293"/> <move id="4" angle="3.4047"/> <move id="5" angle="3.4047"/> <move id="6" angle="22.2096"/> <move id="7" angle="22.2096"/> <move id="8" angle="-40.3582"/> <move id="9" angle="-40.3582"/> <move id="10" angle="22.2096"/> <move id="11" angle="22.2096"/> <move id="12" angle="-3.4047"/> <move id="13" angle="-3.4047"/>
        <move id="14" angle="-51.6692"/> <move id="15" angle="-65.9417"/> <move id="16" angle="13.9804"/> <move id="17" angle="13.9804"/> <move id="18" angle="45.919"/> <move id="19" angle="45.919"/> <move id="20" angle="28.5449"/> <move id="21" angle="28.5449"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="8.5944"/> <move id="1" angle="-31.5127"/>
        <move id="2" angle="-2.7331"/> <move id="3" angle="-2.7331"/> <move id="4" angle="3.2798"/> <move id="5" angle="3.2798"/> <move id="6" angle="21.9309"/> <move id="7" angle="21.9309"/> <move id="8" angle="-39.8117"/> <move id="9" angle="-39.8117"/> <move id="10" angle="21.9309"/> <move id="11" angle="21.9309"/> <move id="12" angle="-3.2798"/> <move id="13" angle="-3.2798"/>
        <move id="14" angle="-51.5662"/> <move id="15" angle="-65.8901"/> <move id="16" angle="14.3239"/> <move id="17" angle="14.3239"/> <move id="18" angle="45.8366"/> <move id="19" angle="45.8366"/> <move id="20" angle="28.6479"/> <move id="21" angle="28.6479"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="9.1098"/> <move id="1" angle="-31.3994"/>
        <move id="2" angle="-2.7293"/> <move id="3" angle="-2.7293"/> <move id="4" angle="3.1456"/> <move id="5" angle="3.1456"/> <move id="6" angle="21.5945"/> <move id="7" angle="21.5945"/> <move id="8" angle="-39.1474"/> <move id="9" angle="-39.1474"/> <move id="10" angle="21.5945"/> <move id="11" angle="21.5945"/> <move id="12" angle="-3.1456"/> <move id="13" angle="-3.1456"/>
        <move id="14" angle="-51.6692"/> <move id="15" angle="-65.9417"/> <move id="16" angle="14.6675"/> <move id="17" angle="14.6675"/> <move id="18" angle="45.919"/> <move id="19" angle="45.919"/> <move id="20" angle="28.5449"/> <move id="21" angle="28.5449"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="9.6235"/> <move id="1" angle="-31.0608"/>
        <move id="2" angle="-2.7176"/> <move id="3" angle="-2.7176"/> <move id="4" angle="3.0071"/> <move id="5" angle="3.0071"/> <move id="6" angle="21.2125"/> <move id="7" angle="21.2125"/> <move id="8" angle="-38.3901"/> <move id="9" angle="-38.3901"/> <move id="10" angle="21.2125"/> <move id="11" angle="21.2125"/> <move id="12" angle="-3.0071"/> <move id="13" angle="-3.0071"/>
        <move id="14" angle="-51.977"/> <move id="15" angle="-66.0955"/> <move id="16" angle="15.01"/> <move id="17" angle="15.01"/> <move id="18" angle="46.1652"/> <move id="19" angle="46.1652"/> <move id="20" angle="28.2371"/> <move id="21" angle="28.2371"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="10.1339"/> <move id="1" angle="-30.5014"/>
        <move id="2" angle="-2.6974"/> <move id="3" angle="-2.6974"/> <move id="4" angle="2.868"/> <move id="5" angle="2.868"/> <move id="6" angle="20.7932"/> <move id="7" angle="20.7932"/> <move id="8" angle="-37.5569"/> <move id="9" angle="-37.5569"/> <move id="10" angle="20.7932"/> <move id="11" angle="20.7932"/> <move id="12" angle="-2.868"/> <move id="13" angle="-2.868"/>
        <move id="14" angle="-52.4855"/> <move id="15" angle="-66.3498"/> <move id="16" angle="15.3503"/> <move id="17" angle="15.3503"/> <move id="18" angle="46.5721"/> <move id="19" angle="46.5721"/> <move id="20" angle="27.7286"/> <move id="21" angle="27.7286"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="10.6394"/> <move id="1" angle="-29.7284"/>
        <move id="2" angle="-2.6681"/> <move id="3" angle="-2.6681"/> <move id="4" angle="2.7312"/> <move id="5" angle="2.7312"/> <move id="6" angle="20.3405"/> <move id="7" angle="20.3405"/> <move id="8" angle="-36.6555"/> <move id="9" angle="-36.6555"/> <move id="10" angle="20.3405"/> <move id="11" angle="20.3405"/> <move id="12" angle="-2.7312"/> <move id="13" angle="-2.7312"/>
        <move id="14" angle="-53.1883"/> <move id="15" angle="-66.7012"/> <move id="16" angle="15.6873"/> <move id="17" angle="15.6873"/> <move id="18" angle="47.1343"/> <move id="19" angle="47.1343"/> <move id="20" angle="27.0258"/> <move id="21" angle="27.0258"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="11.1383"/> <move id="1" angle="-28.7517"/>
        <move id="2" angle="-2.6283"/> <move id="3" angle="-2.6283"/> <move id="4" angle="2.5977"/> <move id="5" angle="2.5977"/> <move id="6" angle="19.853"/> <move id="7" angle="19.853"/> <move id="8" angle="-35.6839"/> <move id="9" angle="-35.6839"/> <move id="10" angle="19.853"/> <move id="11" angle="19.853"/> <move id="12" angle="-2.5977"/> <move id="13" angle="-2.5977"/>
        <move id="14" angle="-54.0762"/> <move id="15" angle="-67.1452"/> <move id="16" angle="16.0199"/> <move id="17" angle="16.0199"/> <move id="18" angle="47.8446"/> <move id="19" angle="47.8446"/> <move id="20" angle="26.1379"/> <move id="21" angle="26.1379"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="11.6289"/> <move id="1" angle="-27.584"/>
        <move id="2" angle="-2.5767"/> <move id="3" angle="-2.5767"/> <move id="4" angle="2.4675"/> <move id="5" angle="2.4675"/> <move id="6" angle="19.3252"/> <move id="7" angle="19.3252"/> <move id="8" angle="-34.6308"/> <move id="9" angle="-34.6308"/> <move id="10" angle="19.3252"/> <move id="11" angle="19.3252"/> <move id="12" angle="-2.4675"/> <move id="13" angle="-2.4675"/>
        <move id="14" angle="-55.1378"/> <move id="15" angle="-67.6759"/> <move id="16" angle="16.347"/> <move id="17" angle="16.347"/> <move id="18" angle="48.6939"/> <move id="19" angle="48.6939"/> <move id="20" angle="25.0763"/> <move id="21" angle="25.0763"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="12.1097"/> <move id="1" angle="-26.2406"/>
        <move id="2" angle="-2.5116"/> <move id="3" angle="-2.5116"/> <move id="4" angle="2.3393"/> <move id="5" angle="2.3393"/> <move id="6" angle="18.7479"/> <move id="7" angle="18.7479"/> <move id="8" angle="-33.4781"/> <move id="9" angle="-33.4781"/> <move id="10" angle="18.7479"/> <move id="11" angle="18.7479"/> <move id="12" angle="-2.3393"/> <move id="13" angle="-2.3393"/>
        <move id="14" angle="-56.359"/> <move id="15" angle="-68.2866"/> <move id="16" angle="16.6675"/> <move id="17" angle="16.6675"/> <move id="18" angle="49.6709"/> <move id="19" angle="49.6709"/> <move id="20" angle="23.8551"/> <move id="21" angle="23.8551"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="12.5789"/> <move id="1" angle="-24.7394"/>
        <move id="2" angle="-2.4316"/> <move id="3" angle="-2.4316"/> <move id="4" angle="2.2112"/> <move id="5" angle="2.2112"/> <move id="6" angle="18.11"/> <move id="7" angle="18.11"/> <move id="8" angle="-32.2038"/> <move id="9" angle="-32.2038"/> <move id="10" angle="18.11"/> <move id="11" angle="18.11"/> <move id="12" angle="-2.2112"/> <move id="13" angle="-2.2112"/>
        <move id="14" angle="-57.7238"/> <move id="15" angle="-68.9689"/> <move id="16" angle="16.9803"/> <move id="17" angle="16.9803"/> <move id="18" angle="50.7627"/> <move id="19" angle="50.7627"/> <move id="20" angle="22.4903"/> <move id="21" angle="22.4903"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="13.0348"/> <move id="1" angle="-23.1004"/>
        <move id="2" angle="-2.3351"/> <move id="3" angle="-2.3351"/> <move id="4" angle="2.0809"/> <move id="5" angle="2.0809"/> <move id="6" angle="17.4004"/> <move id="7" angle="17.4004"/> <move id="8" angle="-30.7859"/> <move id="9" angle="-30.7859"/> <move id="10" angle="17.4004"/> <move id="11" angle="17.4004"/> <move id="12" angle="-2.0809"/> <move id="13" angle="-2.0809"/>
        <move id="14" angle="-59.2138"/> <move id="15" angle="-69.7139"/> <move id="16" angle="17.2843"/> <move id="17" angle="17.2843"/> <move id="18" angle="51.9547"/> <move id="19" angle="51.9547"/> <move id="20" angle="21.0003"/> <move id="21" angle="21.0003"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="13.476"/> <move id="1" angle="-21.3459"/>
        <move id="2" angle="-2.2213"/> <move id="3" angle="-2.2213"/> <move id="4" angle="1.9465"/> <move id="5" angle="1.9465"/> <move id="6" angle="16.6105"/> <move id="7" angle="16.6105"/> <move id="8" angle="-29.2071"/> <move id="9" angle="-29.2071"/> <move id="10" angle="16.6105"/> <move id="11" angle="16.6105"/> <move id="12" angle="-1.9465"/> <move id="13" angle="-1.9465"/>
        <move id="14" angle="-60.8087"/> <move id="15" angle="-70.5114"/> <move id="16" angle="17.5783"/> <move id="17" angle="17.5783"/> <move id="18" angle="53.2306"/> <move id="19" angle="53.2306"/> <move id="20" angle="19.4054"/> <move id="21" angle="19.4054"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="13.9006"/> <move id="1" angle="-19.5003"/>
        <move id="2" angle="-2.09"/> <move id="3" angle="-2.09"/> <move id="4" angle="1.8063"/> <move id="5" angle="1.8063"/> <move id="6" angle="15.7363"/> <move id="7" angle="15.7363"/> <move id="8" angle="-27.4594"/> <move id="9" angle="-27.4594"/> <move id="10" angle="15.7363"/> <move id="11" angle="15.7363"/> <move id="12" angle="-1.8063"/> <move id="13" angle="-1.8063"/>
        <move id="14" angle="-62.4866"/> <move id="15" angle="-71.3503"/> <move id="16" angle="17.8614"/> <move id="17" angle="17.8614"/> <move id="18" angle="54.5729"/> <move id="19" angle="54.5729"/> <move id="20" angle="17.7275"/> <move id="21" angle="17.7275"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="14.3071"/> <move id="1" angle="-17.5894"/>
        <move id="2" angle="-1.9424"/> <move id="3" angle="-1.9424"/> <move id="4" angle="1.6599"/> <move id="5" angle="1.6599"/> <move id="6" angle="14.7806"/> <move id="7" angle="14.7806"/> <move id="8" angle="-25.5485"/> <move id="9" angle="-25.5485"/> <move id="10" angle="14.7806"/> <move id="11" angle="14.7806"/> <move id="12" angle="-1.6599"/> <move id="13" angle="-1.6599"/>
        <move id="14" angle="-64.2237"/> <move id="15" angle="-72.2189"/> <move id="16" angle="18.1324"/> <move id="17" angle="18.1324"/> <move id="18" angle="55.9627"/> <move id="19" angle="55.9627"/> <move id="20" angle="15.9904"/> <move id="21" angle="15.9904"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="14.6938"/> <move id="1" angle="-15.6407"/>
        <move id="2" angle="-1.7806"/> <move id="3" angle="-1.7806"/> <move id="4" angle="1.5079"/> <move id="5" angle="1.5079"/> <move id="6" angle="13.7545"/> <move id="7" angle="13.7545"/> <move id="8" angle="-23.4966"/> <move id="9" angle="-23.4966"/> <move id="10" angle="13.7545"/> <move id="11" angle="13.7545"/> <move id="12" angle="-1.5079"/> <move id="13" angle="-1.5079"/>
        <move id="14" angle="-65.9952"/> <move id="15" angle="-73.1047"/> <move id="16" angle="18.3902"/> <move id="17" angle="18.3902"/> <move id="18" angle="57.3799"/> <move id="19" angle="57.3799"/> <move id="20" angle="14.2189"/> <move id="21" angle="14.2189"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="15.059"/> <move id="1" angle="-13.683"/>
        <move id="2" angle="-1.6085"/> <move id="3" angle="-1.6085"/> <move id="4" angle="1.3523"/> <move id="5" angle="1.3523"/> <move id="6" angle="12.6775"/> <move id="7" angle="12.6775"/> <move id="8" angle="-21.3432"/> <move id="9" angle="-21.3432"/> <move id="10" angle="12.6775"/> <move id="11" angle="12.6775"/> <move id="12" angle="-1.3523"/> <move id="13" angle="-1.3523"/>
        <move id="14" angle="-67.775"/> <move id="15" angle="-73.9945"/> <move id="16" angle="18.6337"/> <move id="17" angle="18.6337"/> <move id="18" angle="58.8036"/> <move id="19" angle="58.8036"/> <move id="20" angle="12.4391"/> <move id="21" angle="12.4391"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="15.4011"/> <move id="1" angle="-11.7459"/>
        <move id="2" angle="-1.4308"/> <move id="3" angle="-1.4308"/> <move id="4" angle="1.196"/> <move id="5" angle="1.196"/> <move id="6" angle="11.5766"/> <move id="7" angle="11.5766"/> <move id="8" angle="-19.1415"/> <move id="9" angle="-19.1415"/> <move id="10" angle="11.5766"/> <move id="11" angle="11.5766"/> <move id="12" angle="-1.196"/> <move id="13" angle="-1.196"/>
        <move id="14" angle="-69.536"/> <move id="15" angle="-74.875"/> <move id="16" angle="18.8618"/> <move id="17" angle="18.8618"/> <move id="18" angle="60.2125"/> <move id="19" angle="60.2125"/> <move id="20" angle="10.6781"/> <move id="21" angle="10.6781"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="15.7185"/> <move id="1" angle="-9.8596"/>
        <move id="2" angle="-1.253"/> <move id="3" angle="-1.253"/> <move id="4" angle="1.0427"/> <move id="5" angle="1.0427"/> <move id="6" angle="10.4824"/> <move id="7" angle="10.4824"/> <move id="8" angle="-16.9533"/> <move id="9" angle="-16.9533"/> <move id="10" angle="10.4824"/> <move id="11" angle="10.4824"/> <move id="12" angle="-1.0427"/> <move id="13" angle="-1.0427"/>
        <move id="14" angle="-71.2508"/> <move id="15" angle="-75.7324"/> <move id="16" angle="19.0734"/> <move id="17" angle="19.0734"/> <move id="18" angle="61.5843"/> <move id="19" angle="61.5843"/> <move id="20" angle="8.9633"/> <move id="21" angle="8.9633"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="16.0094"/> <move id="1" angle="-8.0548"/>
        <move id="2" angle="-1.0806"/> <move id="3" angle="-1.0806"/> <move id="4" angle="0.896"/> <move id="5" angle="0.896"/> <move id="6" angle="9.4262"/> <move id="7" angle="9.4262"/> <move id="8" angle="-14.8411"/> <move id="9" angle="-14.8411"/> <move id="10" angle="9.4262"/> <move id="11" angle="9.4262"/> <move id="12" angle="-0.896"/> <move id="13" angle="-0.896"/>
        <move id="14" angle="-72.8916"/> <move id="15" angle="-76.5528"/> <move id="16" angle="19.2673"/> <move id="17" angle="19.2673"/> <move id="18" angle="62.8969"/> <move id="19" angle="62.8969"/> <move id="20" angle="7.3225"/> <move id="21" angle="7.3225"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="16.2724"/> <move id="1" angle="-6.3618"/>
        <move id="2" angle="-0.9183"/> <move id="3" angle="-0.9183"/> <move id="4" angle="0.7593"/> <move id="5" angle="0.7593"/> <move id="6" angle="8.4355"/> <move id="7" angle="8.4355"/> <move id="8" angle="-12.8599"/> <move id="9" angle="-12.8599"/> <move id="10" angle="8.4355"/> <move id="11" angle="8.4355"/> <move id="12" angle="-0.7593"/> <move id="13" angle="-0.7593"/>
        <move id="14" angle="-74.4307"/> <move id="15" angle="-77.3224"/> <move id="16" angle="19.4426"/> <move id="17" angle="19.4426"/> <move id="18" angle="64.1282"/> <move id="19" angle="64.1282"/> <move id="20" angle="5.7834"/> <move id="21" angle="5.7834"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="16.5056"/> <move id="1" angle="-4.8107"/>
        <move id="2" angle="-0.7699"/> <move id="3" angle="-0.7699"/> <move id="4" angle="0.6351"/> <move id="5" angle="0.6351"/> <move id="6" angle="7.5315"/> <move id="7" angle="7.5315"/> <move id="8" angle="-11.0518"/> <move id="9" angle="-11.0518"/> <move id="10" angle="7.5315"/> <move id="11" angle="7.5315"/> <move id="12" angle="-0.6351"/> <move id="13" angle="-0.6351"/>
        <move id="14" angle="-75.8408"/> <move id="15" angle="-78.0274"/> <move id="16" angle="19.5981"/> <move id="17" angle="19.5981"/> <move id="18" angle="65.2563"/> <move id="19" angle="65.2563"/> <move id="20" angle="4.3733"/> <move id="21" angle="4.3733"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="16.7074"/> <move id="1" angle="-3.4306"/>
        <move id="2" angle="-0.6375"/> <move id="3" angle="-0.6375"/> <move id="4" angle="0.525"/> <move id="5" angle="0.525"/> <move id="6" angle="6.727"/> <move id="7" angle="6.727"/> <move id="8" angle="-9.443"/> <move id="9" angle="-9.443"/> <move id="10" angle="6.727"/> <move id="11" angle="6.727"/> <move id="12" angle="-0.525"/> <move id="13" angle="-0.525"/>
        <move id="14" angle="-77.0954"/> <move id="15" angle="-78.6547"/> <move id="16" angle="19.7327"/> <move id="17" angle="19.7327"/> <move id="18" angle="66.26"/> <move id="19" angle="66.26"/> <move id="20" angle="3.1187"/> <move id="21" angle="3.1187"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="16.8763"/> <move id="1" angle="-2.2495"/>
        <move id="2" angle="-0.5223"/> <move id="3" angle="-0.5223"/> <move id="4" angle="0.4295"/> <move id="5" angle="0.4295"/> <move id="6" angle="6.0272"/> <move id="7" angle="6.0272"/> <move id="8" angle="-8.0434"/> <move id="9" angle="-8.0434"/> <move id="10" angle="6.0272"/> <move id="11" angle="6.0272"/> <move id="12" angle="-0.4295"/> <move id="13" angle="-0.4295"/>
        <move id="14" angle="-78.1691"/> <move id="15" angle="-79.1916"/> <move id="16" angle="19.8452"/> <move id="17" angle="19.8452"/> <move id="18" angle="67.119"/> <move id="19" angle="67.119"/> <move id="20" angle="2.045"/> <move id="21" angle="2.045"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="17.0105"/> <move id="1" angle="-1.2933"/>
        <move id="2" angle="-0.4238"/> <move id="3" angle="-0.4238"/> <move id="4" angle="0.3482"/> <move id="5" angle="0.3482"/> <move id="6" angle="5.4304"/> <move id="7" angle="5.4304"/> <move id="8" angle="-6.8499"/> <move id="9" angle="-6.8499"/> <move id="10" angle="5.4304"/> <move id="11" angle="5.4304"/> <move id="12" angle="-0.3482"/> <move id="13" angle="-0.3482"/>
        <move id="14" angle="-79.0383"/> <move id="15" angle="-79.6262"/> <move id="16" angle="19.9347"/> <move id="17" angle="19.9347"/> <move id="18" angle="67.8143"/> <move id="19" angle="67.8143"/> <move id="20" angle="1.1758"/> <move id="21" angle="1.1758"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="17.1084"/> <move id="1" angle="-0.5862"/>
        <move id="2" angle="-0.3413"/> <move id="3" angle="-0.3413"/> <move id="4" angle="0.2801"/> <move id="5" angle="0.2801"/> <move id="6" angle="4.93"/> <move id="7" angle="4.93"/> <move id="8" angle="-5.8491"/> <move id="9" angle="-5.8491"/> <move id="10" angle="4.93"/> <move id="11" angle="4.93"/> <move id="12" angle="-0.2801"/> <move id="13" angle="-0.2801"/>
        <move id="14" angle="-79.6812"/> <move id="15" angle="-79.9477"/> <move id="16" angle="20"/> <move id="17" angle="20"/> <move id="18" angle="68.3286"/> <move id="19" angle="68.3286"/> <move id="20" angle="0.5329"/> <move id="21" angle="0.5329"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="17.1684"/> <move id="1" angle="-0.1491"/>
        <move id="2" angle="-0.273"/> <move id="3" angle="-0.273"/> <move id="4" angle="0.2239"/> <move id="5" angle="0.2239"/> <move id="6" angle="4.5164"/> <move id="7" angle="4.5164"/> <move id="8" angle="-5.022"/> <move id="9" angle="-5.022"/> <move id="10" angle="4.5164"/> <move id="11" angle="4.5164"/> <move id="12" angle="-0.2239"/> <move id="13" angle="-0.2239"/>
        <move id="14" angle="-80.0786"/> <move id="15" angle="-80.1463"/> <move id="16" angle="20.04"/> <move id="17" angle="20.04"/> <move id="18" angle="68.6465"/> <move id="19" angle="68.6465"/> <move id="20" angle="0.1355"/> <move id="21" angle="0.1355"/>
    </slot>
    <slot delta="0.02">
        <move id="0" angle="17.1887"/> <move id="1" angle="0"/>
        <move id="2" angle="-0.2172"/> <move id="3" angle="-0.2172"/> <move id="4" angle="0.1781"/> <move id="5" angle="0.1781"/> <move id="6" angle="4.1786"/> <move id="7" angle="4.1786"/> <move id="8" angle="-4.3463"/> <move id="9" angle="-4.3463"/> <move id="10" angle="4.1786"/> <move id="11" angle="4.1786"/> <move id="12" angle="-0.1781"/> <move id="13" angle="-0.1781"/>
        <move id="14" angle="-80.2141"/> <move id="15" angle="-80.2141"/> <move id="16" angle="20.0535"/> <move id="17" angle="20.0535"/> <move id="18" angle="68.7549"/> <move id="19" angle="68.7549"/> <move id="20" angle="0"/> <move id="21" angle="0"/>
    </slot>
</behavior>
