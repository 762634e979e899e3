<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../templates/cables.dtd">
<cables default_cable_set="four">
  <cable_set id="four">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>1.0</force_min>
        <force_max>80.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="com">
      <properties>
        <force_min>1.0</force_min>
        <force_max>80.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>1.0</force_min>
        <force_max>80.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 0.0 1.8</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="com">
      <properties>
        <force_min>1.0</force_min>
        <force_max>80.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.0 0.0 1.8</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
  <cable_set id="three">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>0.5</force_min>
        <force_max>100.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="com">
      <properties>
        <force_min>0.5</force_min>
        <force_max>100.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>0.5</force_min>
        <force_max>100.0</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.0 0.0 1.8</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.0 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
